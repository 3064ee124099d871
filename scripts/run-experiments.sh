#!/usr/bin/env bash
# The paper's experiments (docs/scenarios.md, "The paper's experiments") as
# recorded in docs/experiments.md. Usage:
#   scripts/run-experiments.sh [OUT_DIR] [E4_TRIALS] [E4_BASELINE_TRIALS]
# Long: tens of minutes on 2 cores. Every run writes OUT/<run>/results.json.
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
sim="${VCORE_SIM:-$here/build/apps/vcore-sim}"
out="${1:-$here/out/experiments}"
e4_trials="${2:-30}"
e4_base_trials="${3:-10}"
jobs="${VCORE_JOBS:-2}"
mkdir -p "$out"
run() {  # name scenario [flags...]
  local name="$1" sc="$2"; shift 2
  echo "== $name: vcore-sim run $sc $*" | tee -a "$out/commands.txt"
  "$sim" run "$here/scenarios/$sc" --jobs "$jobs" --quiet --out "$out/$name" "$@" 2>&1 | tail -1
}
for v in 1.0 1.5 2.0; do
  for m in ego_swarm ego_formation vcore; do
    run "e3-$m-$v" e3-forest.yaml --method "$m" --speed "$v" --trials 30
  done
done
for m in ego_swarm ego_formation vcore; do
  run "e3dense-$m-1.5" e3-forest-dense.yaml --method "$m" --trials 10
  run "e3sparse-$m-1.5" e3-forest-sparse.yaml --method "$m" --trials 10
done
for v in 1.0 2.0; do
  run "e3dense-vcore-$v" e3-forest-dense.yaml --speed "$v" --trials 10
done
run e1-alloc e1-formation-maintenance.yaml
run e1-no-alloc e1-no-allocation.yaml
run e2-vcore e2-cylinder.yaml
run e2-ego_swarm e2-cylinder.yaml --method ego_swarm
run e3b-vcore e3b-forest-triangle7.yaml --trials 30
run e6-vcore e6-indoor-wall.yaml
run e6-ego_swarm e6-indoor-wall.yaml --method ego_swarm
for v in 1.0 1.5 2.0; do
  for w in 8 10 12; do
    run "e4-vcore-$w-$v" "e4-wall-$w.yaml" --speed "$v" --trials "$e4_trials"
  done
done
run e5-vcore e5-wall-17.yaml --trials "$e4_trials"
run e6-ego_formation e6-indoor-wall.yaml --method ego_formation
for m in ego_swarm ego_formation; do
  run "e5-$m" e5-wall-17.yaml --method "$m" --trials "$e4_base_trials"
  for v in 1.0 1.5 2.0; do
    for w in 8 10 12; do
      run "e4-$m-$w-$v" "e4-wall-$w.yaml" --method "$m" --speed "$v" --trials "$e4_base_trials"
    done
  done
done
# Replan CPU time pooled over every replan of E3, E3-dense, E4, E5 and E6 (N = 4).
python3 "$here/scripts/replan_stats.py" "$out"/e3-*/results.json "$out"/e3dense-*/results.json \
  "$out"/e4-*/results.json "$out"/e5-*/results.json "$out"/e6-*/results.json | tee "$out/replan_stats.txt"
