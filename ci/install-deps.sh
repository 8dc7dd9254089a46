#!/usr/bin/env bash
# Installs every Debian package safeprio needs to build, test and benchmark.
# Idempotent: packages already present are left as they are.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  ccache                              # compiler cache (the CI templates keep it between jobs)
  libeigen3-dev                       # linear algebra everywhere
  libnlopt-dev libnlopt-cxx-dev       # SLSQP baseline
  libbullet-dev libbullet-extras-dev  # multibody dynamics + GJK (bullet-float64)
  liburdfdom-dev liburdfdom-headers-dev  # URDF parsing
  libassimp-dev                       # STL / DAE / OBJ meshes
  libopencv-dev fonts-dejavu-core     # PNG reports, antialiased text
  libxml2-utils                       # xmllint: JUnit files checked against assets/schemas/junit.xsd
  chromium                            # headless browser: the HTML report test
  libwebp-dev                         # animated WebP of the best rollout (report)
  libcli11-dev                        # command line
  libyaml-cpp-dev nlohmann-json3-dev  # scenarios, results
  libtbb-dev                          # thread pool
  libopenmpi-dev openmpi-bin          # batch evaluation across machines
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-14 libclang-rt-14-dev         # libFuzzer and the sanitizer runtimes (ci/sanitize.sh)
  python3-dev pybind11-dev python3-numpy  # the Python package (python/, docs/PYTHON.md)
  python3-pytest                      # its tests (run by ctest)
  python3-cmaes python3-optuna python3-matplotlib  # its examples (examples/, run by a test)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
