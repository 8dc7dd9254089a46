# GitHub Actions: the overnight job (ci/nightly.sh): the analytic benchmark,
# the RB1 and RB2 optimizations with their reports, the full regression
# suite. Copy to .github/workflows/nightly.yml (docs/CI.md).
name: nightly

on:
  schedule:
    - cron: "0 2 * * *"
  workflow_dispatch:

jobs:
  nightly:
    runs-on: ubuntu-latest
    container: debian:12
    timeout-minutes: 240
    env:
      CCACHE_DIR: ${{ github.workspace }}/.ccache
      CCACHE_MAXSIZE: 500M
      BUILD_DIR: build
      NIGHTLY_OUT: runs/nightly
      THREADS: 2
    steps:
      - uses: actions/checkout@v4

      - name: Install the Debian packages
        run: bash ci/install-deps.sh

      - name: Restore the compiler cache
        uses: actions/cache@v4
        with:
          path: .ccache
          key: ccache-nightly-${{ github.sha }}
          restore-keys: ccache-nightly-

      - name: Configure
        run: cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER=ccache

      # Writes runs/nightly/{bench,rb1,rb2,regression}, the JUnit files
      # runs/nightly/*-junit.xml and runs/nightly/summary.md, which it also
      # appends to $GITHUB_STEP_SUMMARY (the job's summary page).
      - name: Nightly benchmark, optimizations and regression suite
        run: bash ci/nightly.sh

      - name: Keep reports, run directories and JUnit files
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: nightly-${{ github.run_number }}
          path: runs/nightly
