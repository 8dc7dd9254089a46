#!/usr/bin/env bash
# The Debian packages CPack builds from the build tree: their control fields
# (Depends found by dpkg-shlibdeps for the executable, the -dev packages for
# the CMake package), their file lists, and the unpacked executable running
# from wherever it was unpacked.
#
#   deb_test.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
tmp=$(mktemp -d /tmp/safeprio-deb.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "deb_test: FAIL: $*" >&2; exit 1; }

cpack --config "$build/CPackConfig.cmake" -G DEB -B "$tmp/out" >"$tmp/cpack.log" 2>&1 || { cat "$tmp/cpack.log"; fail "cpack"; }
runtime=$(ls "$tmp"/out/safeprio_*.deb)
dev=$(ls "$tmp"/out/safeprio-dev_*.deb)
echo "deb_test: built $(basename "$runtime") and $(basename "$dev")"

depends=$(dpkg-deb -f "$runtime" Depends)
echo "deb_test: safeprio Depends: $depends"
for lib in libbullet libassimp liburdfdom-model libopencv-core libopencv-imgcodecs libtbb libnlopt libyaml-cpp \
           fonts-dejavu-core libc6 libstdc++6; do
  grep -q "$lib" <<<"$depends" || fail "safeprio does not depend on $lib"
done
[ "$(dpkg-deb -f "$runtime" Package)" = safeprio ] || fail "package name"
dev_depends=$(dpkg-deb -f "$dev" Depends)
echo "deb_test: safeprio-dev Depends: $dev_depends"
for pkg in "safeprio (=" libeigen3-dev libbullet-dev liburdfdom-dev libassimp-dev libopencv-dev libyaml-cpp-dev \
           libtbb-dev libnlopt-cxx-dev nlohmann-json3-dev; do
  grep -qF "$pkg" <<<"$dev_depends" || fail "safeprio-dev does not depend on $pkg"
done

dpkg-deb -c "$runtime" >"$tmp/runtime.txt"
dpkg-deb -c "$dev" >"$tmp/dev.txt"
for f in ./usr/bin/safeprio ./usr/share/safeprio/scenarios/rb1.yaml ./usr/share/safeprio/baselines/rb1.json \
         ./usr/share/safeprio/robots/kuka_lwr4/meshes/link_3.stl ./usr/share/safeprio/schemas/junit.xsd; do
  grep -qF " $f" "$tmp/runtime.txt" || fail "safeprio lacks $f"
done
for f in ./usr/lib/cmake/safeprio/safeprioConfig.cmake ./usr/include/safeprio/engine/rollout/rollout.hpp \
         ./usr/lib/libsafeprio_engine_rollout.a; do
  grep -qF " $f" "$tmp/dev.txt" || grep -qE " \./usr/lib/[^ ]*$(basename "$f")$" "$tmp/dev.txt" || fail "safeprio-dev lacks $f"
done

# Unpacked anywhere, the executable finds its assets beside itself.
dpkg-deb -x "$runtime" "$tmp/root"
"$tmp/root/usr/bin/safeprio" version | tee "$tmp/version.txt"
grep -qF "data: $tmp/root/usr/share/safeprio" "$tmp/version.txt" || fail "unpacked binary does not find its assets"
(cd "$tmp" && "$tmp/root/usr/bin/safeprio" regress rb1_start --replay-only) || fail "regress rb1_start from the package"

# python3-safeprio (when the build has the Python package): the module beside
# the unpacked safeprio package's assets, imported by the system python3.
python=$(ls "$tmp"/out/python3-safeprio_*.deb 2>/dev/null || true)
if [ -n "$python" ]; then
  py_depends=$(dpkg-deb -f "$python" Depends)
  echo "deb_test: python3-safeprio Depends: $py_depends"
  for pkg in "safeprio (=" "python3 (>=" "python3 (<<" python3-numpy libstdc++6; do
    grep -qF "$pkg" <<<"$py_depends" || fail "python3-safeprio does not depend on $pkg"
  done
  dpkg-deb -c "$python" >"$tmp/python.txt"
  grep -qE " \./usr/lib/python3/dist-packages/safeprio/_safeprio[^ ]*\.so$" "$tmp/python.txt" ||
    fail "python3-safeprio lacks the extension module"
  for f in __init__.py __init__.pyi py.typed; do
    grep -qF " ./usr/lib/python3/dist-packages/safeprio/$f" "$tmp/python.txt" || fail "python3-safeprio lacks $f"
  done
  dpkg-deb -x "$python" "$tmp/root"
  (cd "$tmp" && PYTHONPATH="$tmp/root/usr/lib/python3/dist-packages" /usr/bin/python3 -c \
    "import safeprio; assert safeprio.data_dir() == '$tmp/root/usr/share/safeprio', safeprio.data_dir(); print('python3-safeprio', safeprio.__version__, safeprio.Scenario('rb1').parameter_count)") ||
    fail "import safeprio from the unpacked package"
else
  echo "deb_test: no python3-safeprio package (the build has no Python package)"
fi
echo "deb_test: ok"
