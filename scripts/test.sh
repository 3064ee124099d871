#!/usr/bin/env bash
# README command 2: install dependencies, build, run every test.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bash "$here/scripts/install-deps.sh"
bash "$here/scripts/build.sh"
cd "${VCORE_BUILD_DIR:-$here/build}"
ctest --output-on-failure -j "${VCORE_JOBS:-2}" --timeout 900
