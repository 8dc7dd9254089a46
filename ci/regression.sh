#!/usr/bin/env bash
# Regression tests of the current controller and optimizer against the stored
# best fitnesses in assets/baselines/ (docs/REGRESSION.md). Builds safeprio if
# needed, writes runs/regression/regression.json and one run directory per
# optimization baseline, and exits with safeprio regress's status:
# 0 all checks pass, 1 a check failed, 2 bad input.
#
#   ci/regression.sh [more `safeprio regress` options, e.g. --replay-only, --threads 2, --report]
#
# Environment: BUILD_DIR (default build), REGRESSION_OUT (default runs/regression),
# JOBS (build parallelism, default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
out=${REGRESSION_OUT:-runs/regression}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --target safeprio --parallel "${JOBS:-2}"
exec "$build/bin/safeprio" regress assets/baselines/*.json --out "$out" "$@"
