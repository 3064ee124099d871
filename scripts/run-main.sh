#!/usr/bin/env bash
# README command 1: install dependencies, build, fly the paper's forest
# experiment (E3, 4 drones) with vcore-sim, print the table, write plots.
# Figures (top view, e_dev and speed over time) are written by vcore-sim's
# plotting step. Extra arguments go to vcore-sim (e.g. --trials 30 --speed 2.0 --method ego_swarm).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bash "$here/scripts/install-deps.sh"
VCORE_BUILD_DIR="${VCORE_BUILD_DIR:-$here/build}" bash "$here/scripts/build.sh" >/dev/null
build="${VCORE_BUILD_DIR:-$here/build}"
out="${VCORE_OUT:-$here/out/e3-forest}"
"$build/apps/vcore-sim" run "$here/scenarios/e3-forest.yaml" --trials 5 --jobs 2 --out "$out" "$@"
# vcore-sim ran the plotting step (scripts/plot_results.py) into $out.
echo "figures: $(ls "$out"/*.png 2>/dev/null | tr '\n' ' ')"
