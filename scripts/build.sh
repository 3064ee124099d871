#!/usr/bin/env bash
# Configure and build vcore into ${VCORE_BUILD_DIR:-build} (Release, Ninja, ccache when present).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${VCORE_BUILD_DIR:-$here/build}"
launcher=()
# Paths relative to the tree, so that a clone elsewhere (tests/fresh_clone.cmake) hits the same cache.
export CCACHE_BASEDIR="$here"
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
# VCORE_REQUIRE_OPTIONAL: every part must be built here (install-deps.sh installs what they need).
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DVCORE_REQUIRE_OPTIONAL=ON "${launcher[@]}" "$@"
cmake --build "$build" -j "${VCORE_JOBS:-2}"
