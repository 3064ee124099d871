#!/usr/bin/env bash
# Install the Debian 12 packages vcore needs, skipping what is present.
# Runs apt-get update once, only when something is missing.
set -euo pipefail
pkgs=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libnlopt-dev libnlopt-cxx-dev liblbfgs-dev libsuitesparse-dev
  liboctomap-dev libfcl-dev libccd-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  cyclonedds-dev cyclonedds-tools
  python3 python3-matplotlib
  chromium fonts-dejavu-core   # tests/replay: the replay page in headless Chromium
  git ccache
  clang libclang-rt-14-dev llvm   # scripts/fuzz.sh: libFuzzer + sanitizer runtimes, llvm-symbolizer
)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "vcore: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
