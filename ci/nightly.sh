#!/usr/bin/env bash
# The overnight job (docs/REGRESSION.md): the paper-protocol analytic
# benchmark, the RB1 and RB2 optimizations with their reports, a reduced
# robot benchmark, and the
# regression suite. Every stage runs even when an earlier one failed; the job
# exits with the highest stage status (0 all fine, 1 a check failed, 2 bad
# input, 75/130/143 a stopped optimization).
#
#   ci/nightly.sh
#
# Environment: BUILD_DIR (default build), NIGHTLY_OUT (default runs/nightly),
# THREADS (worker threads per stage, default 2), JOBS (build parallelism, default 2).
set -uo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
out=${NIGHTLY_OUT:-runs/nightly}
threads=${THREADS:-2}

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release || exit 2
fi
cmake --build "$build" --target safeprio --parallel "${JOBS:-2}" || exit 2
safeprio="$build/bin/safeprio"
mkdir -p "$out"

status=0
stage() {
  local name=$1
  shift
  local start=$SECONDS
  echo "nightly: $name: $*"
  "$@"
  local rc=$?
  echo "nightly: $name: exit $rc after $((SECONDS - start)) s"
  [ "$rc" -gt "$status" ] && status=$rc
  return 0
}

"$safeprio" version
stage bench "$safeprio" bench analytic --threads "$threads" --out "$out/bench"
stage rb1 "$safeprio" optimize assets/scenarios/rb1.yaml --threads "$threads" --quiet --out "$out/rb1"
stage rb2 "$safeprio" optimize assets/scenarios/rb2.yaml --threads "$threads" --quiet --out "$out/rb2"
# The robot benchmark, reduced (docs/BENCHMARKS.md "Robot benchmarks"):
# 2 scenarios x 4 methods x 10 repetitions x 1000 rollouts, about 0.8 h on 2 quiet cores.
stage bench-robot "$safeprio" bench robot --scenarios rb1,rb2 --reps 10 --budget 1000 --threads "$threads" \
  --quiet --out "$out/bench-robot"
stage regression env BUILD_DIR="$build" REGRESSION_OUT="$out/regression" \
  bash ci/regression.sh --threads "$threads" --report
echo "nightly: done, exit $status (reports: $out/*/report.md)"
exit "$status"
