#!/usr/bin/env bash
# The installed package, used as someone else would: install the build into a
# temporary prefix, move the prefix, hide the source tree, then
#   - run the installed binary's main job (a short RB1 optimization with its
#     report, a replay of a bundled baseline) with the bundled assets only;
#   - build a consumer project against the installed CMake package and run
#     one rollout through the library (tests/install/consumer).
#
#   - (python) import the installed Python package with the system python3
#     and evaluate the RB1 start, bit for bit equal to the installed CLI.
#
#   install_test.sh SOURCE_DIR BUILD_DIR [binary|consumer|python [PYTHON_DIR]]
set -euo pipefail
src=$(cd "$1" && pwd)
build=$(cd "$2" && pwd)
mode=${3:-binary}
tmp=$(mktemp -d /tmp/safeprio-install.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install_test: FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/staged" >"$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install"; }
mv "$tmp/staged" "$tmp/prefix"  # the prefix must be relocatable
p=$tmp/prefix
for f in bin/safeprio share/safeprio/scenarios/rb1.yaml share/safeprio/baselines/rb1_start.json \
         share/safeprio/robots/kuka_lwr4/kuka_lwr4.urdf share/safeprio/schemas/junit.xsd \
         lib/cmake/safeprio/safeprioConfig.cmake lib/cmake/safeprio/safeprioTargets.cmake \
         include/safeprio/engine/rollout/rollout.hpp include/safeprio/optimize/optimizer.hpp; do
  [ -e "$p/$f" ] || fail "$f not installed"
done
# No path of the build machine's source tree is compiled into the binary.
if grep -qaF "$src/" "$p/bin/safeprio"; then fail "bin/safeprio contains the source path $src"; fi

# Runs "$@" where the source tree (and the build tree inside it) cannot be
# seen: a private mount namespace with an empty tmpfs over it.
hidden() {
  if [ "$hide" = yes ]; then
    unshare --mount -- sh -c 'mount -t tmpfs none "$0" && cd "$1" && shift && exec "$@"' "$src" "$tmp" "$@"
  else
    (cd "$tmp" && "$@")
  fi
}
hide=no
if unshare --mount -- sh -c 'mount -t tmpfs none "$0" && test ! -e "$0/CMakeLists.txt"' "$src" 2>/dev/null; then
  hide=yes
else
  echo "install_test: cannot hide the source tree (unshare/mount not permitted); relying on the moved prefix"
fi

if [ "$mode" = binary ]; then
  hidden "$p/bin/safeprio" version | tee "$tmp/version.txt"
  grep -qF "data: $p/share/safeprio" "$tmp/version.txt" || fail "installed binary does not find $p/share/safeprio"
  hidden "$p/bin/safeprio" optimize rb1 --budget 12 --threads 1 --quiet --out "$tmp/run" || fail "optimize rb1"
  for f in result.json config.yaml best_rollout.csv report.md report.html convergence.png filmstrip.png; do
    [ -s "$tmp/run/$f" ] || fail "run directory lacks $f"
  done
  hidden "$p/bin/safeprio" regress rb1_start --replay-only --junit "$tmp/regress.xml" || fail "regress rb1_start"
  grep -q 'failures="0"' "$tmp/regress.xml" || fail "regress JUnit reports failures"
  # SAFEPRIO_DATA_DIR overrides the prefix.
  cp -r "$p/share/safeprio" "$tmp/data2"
  hidden env SAFEPRIO_DATA_DIR="$tmp/data2" "$p/bin/safeprio" version | grep -qF "data: $tmp/data2" ||
    fail "SAFEPRIO_DATA_DIR is not used"
  if hidden env SAFEPRIO_DATA_DIR="$tmp/none" "$p/bin/safeprio" optimize rb1 --budget 2 --out "$tmp/x" 2>"$tmp/err.txt"; then
    fail "a missing data directory was accepted"
  fi
  grep -q "SAFEPRIO_DATA_DIR" "$tmp/err.txt" || fail "the error does not say where the assets were looked for"
  echo "install_test: installed binary ran from $p (source tree hidden: $hide)"
elif [ "$mode" = python ]; then
  site=$p/${4:-lib/python3/dist-packages}
  [ -d "$site/safeprio" ] || fail "the Python package is not installed in $site"
  hidden env PYTHONPATH="$site" /usr/bin/python3 -c "import safeprio, sys; print(safeprio.__version__)" |
    tee "$tmp/pyversion.txt"
  hidden "$p/bin/safeprio" --version | grep -qF "safeprio $(cat "$tmp/pyversion.txt")" || fail "versions differ"
  # The RB1 start through the package, then through the CLI's replay: bitwise.
  hidden env PYTHONPATH="$site" /usr/bin/python3 - "$tmp/start.json" <<'PY' || fail "evaluate through the package"
import json, sys
import safeprio
scenario = safeprio.Scenario("rb1")
assert safeprio.data_dir().endswith("/share/safeprio"), safeprio.data_dir()
phi, g = safeprio.Problem(scenario, threads=2).evaluate(scenario.start)
with open(sys.argv[1], "w") as f:
    json.dump({"best_params": list(map(float, scenario.start)), "best_fitness": phi, "constraints": list(map(float, g))}, f)
print("package: evaluate of the RB1 start:", repr(phi))
PY
  params=$(/usr/bin/python3 -c "import json,sys; print(','.join(repr(v) for v in json.load(open(sys.argv[1]))['best_params']))" "$tmp/start.json")
  hidden "$p/bin/safeprio" simulate rb1 --params "$params" | tee "$tmp/simulate.txt"
  hidden "$p/bin/safeprio" replay rb1 --result "$tmp/start.json" | tee "$tmp/replay.txt" || fail "replay differs"
  grep -q "matches the stored result bitwise" "$tmp/replay.txt" || fail "the package's evaluate differs from the CLI"
  echo "install_test: Python package imported from $site (source tree hidden: $hide)"
else
  cp -r "$src/tests/install/consumer" "$tmp/consumer"
  hidden cmake -S "$tmp/consumer" -B "$tmp/consumer/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$p" >"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "configure the consumer"; }
  hidden cmake --build "$tmp/consumer/build" >>"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "build the consumer"; }
  hidden "$tmp/consumer/build/consumer" || fail "the consumer's rollout"
  echo "install_test: consumer built against $p (source tree hidden: $hide)"
fi
