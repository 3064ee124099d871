#!/usr/bin/env bash
# Configure and build vcore into ${VCORE_BUILD_DIR:-build} (Release, Ninja, ccache when present).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${VCORE_BUILD_DIR:-$here/build}"
launcher=()
# Paths relative to the tree, so that a clone elsewhere (tests/fresh_clone.cmake) hits the same cache.
export CCACHE_BASEDIR="$here"
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@"
cmake --build "$build" -j "${VCORE_JOBS:-2}"
