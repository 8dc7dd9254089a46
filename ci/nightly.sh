#!/usr/bin/env bash
# The overnight job (docs/REGRESSION.md): the paper-protocol analytic
# benchmark, the RB1 and RB2 optimizations with their reports, a reduced
# robot benchmark, the iCub E1 and E2 experiments (25 repetitions at a reduced
# budget, ICUB_BUDGET, default 150 evaluations each: about 2 x 25 x 150 x 0.3 s
# / 2 threads = 20 min on two cores), the standing E1 and E2 (issue 26) with
# the issue's full protocol, 25 repetitions x 300 rollouts each (STANDING_REPS,
# STANDING_BUDGET; about 7500 x 1.6 s = 3.3 h of CPU each,
# docs/BENCHMARKS.md "Standing E1/E2"; STANDING=0 skips them) and the
# regression suite. Every stage runs even when an earlier one failed; the job
# exits with the highest stage status (0 all fine, 1 a check failed, 2 bad
# input, 75/130/143 a stopped optimization).
#
#   ci/nightly.sh
#
# Writes NIGHTLY_OUT/{bench,rb1,rb2,regression} with their reports, the JUnit
# files NIGHTLY_OUT/bench-junit.xml and regress-junit.xml, and
# NIGHTLY_OUT/<stage>.log, and
# NIGHTLY_OUT/summary.md (one table of the stages and the key numbers), which
# is also appended to $GITHUB_STEP_SUMMARY when that is set (GitHub Actions).
#
# Then the sanitizer and fuzzing stages of ci/sanitize.sh (docs/RELIABILITY.md
# "Sanitizers and fuzzing"), each in its own build folder beside BUILD_DIR:
# asan (gcc ASan + UBSan: the unit tests and the bad-input corpus), tsan (gcc
# TSan: the batch, MPI-queue, robust-evaluation, experiment, interrupt and
# benchmark-suite tests) and fuzz
# (clang + libFuzzer: every target for FUZZ_SECONDS, default 60, on a scratch
# copy of its seed corpus in NIGHTLY_OUT/fuzz). SANITIZE=0 skips the three (three more builds of most of
# the project, about an hour on two cores).
#
# Environment: BUILD_DIR (default build), NIGHTLY_OUT (default runs/nightly),
# THREADS (worker threads per stage, default 2), JOBS (build parallelism, default 2),
# ICUB_BUDGET (evaluations per repetition of the iCub experiments, default 150),
# STANDING (0: no standing E1/E2), STANDING_REPS (default 25), STANDING_BUDGET
# (evaluations per repetition, default 300),
# SANITIZE (0: no sanitizer stages), FUZZ_SECONDS (per fuzz target, default 60).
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
summary="$out/summary.md"
printf '# safeprio nightly\n\n%s\n\n| stage | exit | time (s) |\n|---|---|---|\n' "$("$safeprio" version | head -n 1)" >"$summary"
stage() {
  local name=$1
  shift
  local start=$SECONDS
  echo "nightly: $name: $*"
  "$@" 2>&1 | tee "$out/$name.log"
  local rc=${PIPESTATUS[0]}
  echo "nightly: $name: exit $rc after $((SECONDS - start)) s"
  echo "| $name | $rc | $((SECONDS - start)) |" >>"$summary"
  [ "$rc" -gt "$status" ] && status=$rc
  return 0
}
# The run report's headline numbers, for the summary.
key_numbers() {
  local name=$1 report=$2
  [ -f "$report" ] || return 0
  echo "" >>"$summary"
  echo "## $name" >>"$summary"
  echo "" >>"$summary"
  # The run table at the top of report.md, before the first figure's heading.
  sed -n '1,/^## /p' "$report" | grep -E '^\| (best fitness|start fitness|violated constraints|evaluations|wall time) ' >"$out/.rows" || true
  if [ -s "$out/.rows" ]; then
    printf '| quantity | value |\n|---|---|\n' >>"$summary"
    cat "$out/.rows" >>"$summary"
  fi
  rm -f "$out/.rows"
}

"$safeprio" version
stage bench "$safeprio" bench analytic --threads "$threads" --out "$out/bench" --junit "$out/bench-junit.xml"
stage rb1 "$safeprio" optimize assets/scenarios/rb1.yaml --threads "$threads" --quiet --out "$out/rb1"
stage rb2 "$safeprio" optimize assets/scenarios/rb2.yaml --threads "$threads" --quiet --out "$out/rb2"
# The robot benchmark, reduced (docs/BENCHMARKS.md "Robot benchmarks"):
# 2 scenarios x 4 methods x 10 repetitions x 1000 rollouts, about 0.8 h on 2 quiet cores.
stage bench-robot "$safeprio" bench robot --scenarios rb1,rb2 --reps 10 --budget 1000 --threads "$threads" \
  --quiet --out "$out/bench-robot"
icub_budget=${ICUB_BUDGET:-150}
stage icub_e1 "$safeprio" optimize assets/scenarios/icub_e1.yaml --budget "$icub_budget" --threads "$threads" --quiet \
  --out "$out/icub_e1"
stage icub_e2 "$safeprio" optimize assets/scenarios/icub_e2.yaml --budget "$icub_budget" --threads "$threads" --quiet \
  --out "$out/icub_e2"
if [ "${STANDING:-1}" != 0 ]; then
  standing_reps=${STANDING_REPS:-25}
  standing_budget=${STANDING_BUDGET:-300}
  stage icub_e1_standing "$safeprio" optimize assets/scenarios/icub_e1_standing.yaml --reps "$standing_reps" \
    --budget "$standing_budget" --threads "$threads" --quiet --out "$out/icub_e1_standing"
  stage icub_e2_standing "$safeprio" optimize assets/scenarios/icub_e2_standing.yaml --reps "$standing_reps" \
    --budget "$standing_budget" --threads "$threads" --quiet --out "$out/icub_e2_standing"
fi
stage regression env BUILD_DIR="$build" REGRESSION_OUT="$out/regression" \
  bash ci/regression.sh --threads "$threads" --report --junit "$out/regress-junit.xml"
if [ "${SANITIZE:-1}" != 0 ]; then
  # ci/sanitize.sh builds only the targets each stage runs, in BUILD_DIR-asan, -tsan, -fuzz.
  stage asan env BUILD_DIR="$build" bash ci/sanitize.sh asan
  stage tsan env BUILD_DIR="$build" bash ci/sanitize.sh tsan
  stage fuzz env BUILD_DIR="$build" FUZZ_OUT="$out/fuzz" FUZZ_SECONDS="${FUZZ_SECONDS:-60}" bash ci/sanitize.sh fuzz
fi
key_numbers rb1 "$out/rb1/report.md"
key_numbers rb2 "$out/rb2/report.md"
if [ -f "$out/regression/regression.json" ]; then
  printf '\n## regression\n\n```\n' >>"$summary"
  grep -E "^(PASS|FAIL) " "$out/regression.log" >>"$summary" || true
  printf '```\n' >>"$summary"
fi
printf '\nOverall exit status: %s (reports: report.md / report.html in each stage directory).\n' "$status" >>"$summary"
if [ -n "${GITHUB_STEP_SUMMARY:-}" ]; then
  cat "$summary" >>"$GITHUB_STEP_SUMMARY"
fi
echo "nightly: done, exit $status (reports: $out/*/report.md, summary: $summary)"
exit "$status"
