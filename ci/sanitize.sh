#!/usr/bin/env bash
# The sanitizer and fuzzing stages (docs/RELIABILITY.md "Sanitizers and
# fuzzing"). Each stage configures its own build folder beside the normal one
# and builds only the targets it runs.
#
#   ci/sanitize.sh corpus   clang 14, ASan + UBSan + libFuzzer coverage (BUILD-fuzz):
#                           the bad-input corpus (tests/corpus) on the sanitized
#                           executable, then each fuzz target once over its seeds
#   ci/sanitize.sh fuzz     the fuzz targets of the same build on a scratch copy of
#                           their seeds, mutation seed FUZZ_SEED (default 1), for
#                           FUZZ_SECONDS each (default 60) or, with FUZZ_RUNS, a
#                           fixed number of executions each: FUZZ_RUNS=N, or
#                           FUZZ_RUNS=ci for the per-target counts below
#   ci/sanitize.sh asan     gcc, ASan + UBSan (BUILD-asan): the unit tests and the corpus
#   ci/sanitize.sh tsan     gcc, TSan (BUILD-tsan): the tests that run threads
#                           (TBB batches, the MPI slot queue, parallel repetitions)
#
# .ci/run runs `fuzz` with FUZZ_RUNS=ci: a fixed seed and a fixed number of
# executions, so a faster machine does not run more inputs than a slower one
# (a time budget once failed CI on an input the local run never reached). The
# inputs are still not the same on every machine: libFuzzer orders equal-size
# seed files as the file system lists them, and its coverage feedback sees
# address-dependent paths; a CI finding that a local run misses is a real one
# all the same (its input is in the log's crash file). ci/nightly.sh runs
# `asan`, `tsan` and `fuzz` (60 s). Any sanitizer finding fails the stage:
# UBSan halts on the first report, ASan reports leaks, TSan halts on the
# first race. ci/lsan.supp and ci/tsan.supp name the only suppressed reports
# (inside uninstrumented system libraries), each with its reason.
#
# Environment: BUILD_DIR (default build; the stages use BUILD_DIR-fuzz,
# -asan, -tsan), JOBS (build parallelism, default 2), FUZZ_SECONDS,
# FUZZ_OUT (scratch corpora and crash files, default runs/fuzz).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
jobs=${JOBS:-2}
fuzz_targets=(scenario urdf mesh checkpoint baseline)
# FUZZ_RUNS=ci: executions per target, about 15 s each on a CI core (the
# scenario target reads every mesh of a valid scenario's robot: ~330 per s).
declare -A fuzz_ci_runs=([scenario]=5000 [urdf]=14000 [mesh]=900 [checkpoint]=75000 [baseline]=250000)

export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0"
export LSAN_OPTIONS="suppressions=$PWD/ci/lsan.supp"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=7:suppressions=$PWD/ci/tsan.supp"

# configure DIR CMAKE-ARGS...: the build folder, RelWithDebInfo at -O1 with
# line tables (readable stacks, half the compile time of -O2), no benchmarks.
configure() {
  local dir=$1
  shift
  [ -f "$dir/CMakeCache.txt" ] && return 0
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSAFEPRIO_BUILD_BENCHMARKS=OFF "${launcher[@]}" "$@"
}

fuzz_build() {
  configure "$build-fuzz" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
    "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
    -DSAFEPRIO_SANITIZE=address,undefined -DSAFEPRIO_FUZZ=ON
  cmake --build "$build-fuzz" --parallel "$jobs" --target "${fuzz_targets[@]/#/fuzz_}" "$@"
}

case "${1:-}" in
  corpus)
    fuzz_build safeprio sanitize_corpus_tests
    "$build-fuzz/bin/sanitize_corpus_tests"
    ctest --test-dir "$build-fuzz" -R '^fuzz\.' --output-on-failure
    ;;
  fuzz)
    fuzz_build
    out=${FUZZ_OUT:-runs/fuzz}
    status=0
    for target in "${fuzz_targets[@]}"; do
      # New inputs go to a scratch copy; the seeds in the repository stay as they are.
      rm -rf "${out:?}/$target" && mkdir -p "$out/$target" && cp -r "tests/fuzz/corpus/$target/." "$out/$target/"
      rc=0
      # A fixed mutation seed (FUZZ_SEED, default 1): the same inputs in the same
      # order on every run, so a CI failure is the code's, not the draw's.
      budget=(-max_total_time="${FUZZ_SECONDS:-60}")
      case "${FUZZ_RUNS:-}" in
        "") ;;
        ci) budget=(-runs="${fuzz_ci_runs[$target]}") ;;
        *) budget=(-runs="$FUZZ_RUNS") ;;
      esac
      "$build-fuzz/bin/fuzz_$target" -seed="${FUZZ_SEED:-1}" "${budget[@]}" -rss_limit_mb=4096 -print_final_stats=1 \
        -artifact_prefix="$out/$target-" "$out/$target" >"$out/$target.log" 2>&1 || rc=$?
      echo "fuzz_$target: $(grep -E '^stat::number_of_executed_units' "$out/$target.log" | grep -oE '[0-9]+$' || echo '?') executions," \
        "$(grep -E '^stat::average_exec_per_sec' "$out/$target.log" | grep -oE '[0-9]+$' || echo '?') per second, exit $rc"
      if [ "$rc" -ne 0 ]; then
        tail -n 60 "$out/$target.log"
        echo "sanitize: fuzz_$target found a crash: $out/$target.log, $out/$target-*"
        status=1
      fi
    done
    exit $status
    ;;
  asan)
    configure "$build-asan" "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DSAFEPRIO_SANITIZE=address,undefined
    cmake --build "$build-asan" --parallel "$jobs" --target safeprio sanitize_corpus_tests \
      optimize_unit_tests control_unit_tests engine_unit_tests reports_unit_tests
    ctest --test-dir "$build-asan" -L unit -R '^(optimize|control|engine|reports)\.' --output-on-failure -j "$jobs"
    "$build-asan/bin/sanitize_corpus_tests"
    ;;
  tsan)
    configure "$build-tsan" "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DSAFEPRIO_SANITIZE=thread
    cmake --build "$build-tsan" --parallel "$jobs" --target sanitize_thread_tests
    "$build-tsan/bin/sanitize_thread_tests"
    ;;
  *)
    echo "usage: ci/sanitize.sh corpus|fuzz|asan|tsan" >&2
    exit 2
    ;;
esac
