# GitHub Actions: build, test and replay the regression baselines on every
# pull request. Copy to .github/workflows/pull-request.yml (docs/CI.md).
name: pull-request

on:
  pull_request:
  push:
    branches: [main]

jobs:
  build-and-test:
    runs-on: ubuntu-latest
    container: debian:12
    env:
      CCACHE_DIR: ${{ github.workspace }}/.ccache
      CCACHE_MAXSIZE: 500M
    steps:
      - uses: actions/checkout@v4

      - name: Install the Debian packages
        run: bash ci/install-deps.sh

      - name: Restore the compiler cache
        uses: actions/cache@v4
        with:
          path: .ccache
          key: ccache-pr-${{ github.sha }}
          restore-keys: |
            ccache-pr-
            ccache-nightly-

      - name: Configure
        run: cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER=ccache

      - name: Build
        run: cmake --build build --parallel 2

      - name: Tests
        run: ctest --test-dir build --output-on-failure --parallel 2 --label-exclude slow --output-junit ctest-junit.xml

      - name: Regression baselines (replay only)
        run: ./build/bin/safeprio regress assets/baselines/*.json --replay-only --junit build/regress-junit.xml

      - name: Keep the test results
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: test-results
          path: |
            build/ctest-junit.xml
            build/regress-junit.xml
