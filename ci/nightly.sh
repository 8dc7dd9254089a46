#!/usr/bin/env bash
# The overnight job (docs/REGRESSION.md): the paper-protocol analytic
# benchmark, the RB1 and RB2 optimizations with their reports, the iCub E1
# and E2 experiments (25 repetitions at a reduced budget, ICUB_BUDGET, default
# 150 evaluations each: about 2 x 25 x 150 x 0.3 s / 2 threads = 20 min on two
# cores) and the regression suite. Every stage runs even when an earlier one failed; the job
# exits with the highest stage status (0 all fine, 1 a check failed, 2 bad
# input, 75/130/143 a stopped optimization).
#
#   ci/nightly.sh
#
# Environment: BUILD_DIR (default build), NIGHTLY_OUT (default runs/nightly),
# THREADS (worker threads per stage, default 2), JOBS (build parallelism, default 2),
# ICUB_BUDGET (evaluations per repetition of the iCub experiments, default 150).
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
icub_budget=${ICUB_BUDGET:-150}
stage icub_e1 "$safeprio" optimize assets/scenarios/icub_e1.yaml --budget "$icub_budget" --threads "$threads" --quiet \
  --out "$out/icub_e1"
stage icub_e2 "$safeprio" optimize assets/scenarios/icub_e2.yaml --budget "$icub_budget" --threads "$threads" --quiet \
  --out "$out/icub_e2"
stage regression env BUILD_DIR="$build" REGRESSION_OUT="$out/regression" \
  bash ci/regression.sh --threads "$threads" --report
echo "nightly: done, exit $status (reports: $out/*/report.md)"
exit "$status"
