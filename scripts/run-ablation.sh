#!/usr/bin/env bash
# The ablation of docs/experiments.md ("Ablation"): the paper profile, the
# paper profile with EGO-Swarm-style retries, ours, and ours without each
# addition in turn, over E3 (three speeds), E4 (8 / 10 / 12 m), E5 and E6.
# Usage: scripts/run-ablation.sh [OUT_DIR] [TRIALS] [VARIANT ...]
# (variants: paper paper+ego vcore -NAME, NAME from docs/scenarios.md
# "planner.additions"; default: all). Long: about 3 minutes per variant at
# 30 trials on 2 idle cores. Every run writes OUT/<variant>/<cell>/results.json;
# scripts/ablation_table.py OUT prints the table.
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
sim="${VCORE_SIM:-$here/build/apps/vcore-sim}"
out="${1:-$here/out/ablation}"
trials="${2:-30}"
shift 2 2>/dev/null || shift $#
jobs="${VCORE_JOBS:-2}"
variants=("$@")
if [ ${#variants[@]} -eq 0 ]; then
  variants=(paper paper+ego vcore)
  for a in drop_core_term drop_core_term_on_limits core_path_guides conflict_stops slow_core_after_unresolved restore_core_speed \
           varied_retries escapes detours budget_growth topologies close_gap_sigma alas_at_core round_obstacle_ends; do
    variants+=("-$a")
  done
fi
for v in "${variants[@]}"; do
  case "$v" in
    paper) lines="  profile: paper" ;;
    paper+ego) lines=$'  profile: paper\n  additions: {varied_retries: true, topologies: true}' ;;
    vcore) lines="  profile: vcore" ;;
    -*) lines="  additions: {${v#-}: false}" ;;
    *) echo "unknown variant '$v'" >&2; exit 2 ;;
  esac
  d="$out/$v"
  mkdir -p "$d/scenarios"
  for f in e3-forest e4-wall-8 e4-wall-10 e4-wall-12 e5-wall-17 e6-indoor-wall; do
    # The planner lines go under the scenario's own `planner:` (every one has it).
    awk -v add="$lines" '{print} /^planner:[[:space:]]*$/ && !done {print add; done=1}' \
      "$here/scenarios/$f.yaml" > "$d/scenarios/$f.yaml"
    grep -q "^planner:" "$d/scenarios/$f.yaml" || printf 'planner:\n%s\n' "$lines" >> "$d/scenarios/$f.yaml"
  done
  for s in 1.0 1.5 2.0; do
    "$sim" run "$d/scenarios/e3-forest.yaml" --speed "$s" --trials "$trials" --jobs "$jobs" --quiet --no-plots \
      --no-replay --out "$d/e3-forest-$s" | tail -1
  done
  for f in e4-wall-8 e4-wall-10 e4-wall-12 e5-wall-17; do
    "$sim" run "$d/scenarios/$f.yaml" --trials "$trials" --jobs "$jobs" --quiet --no-plots --no-replay --out "$d/$f" | tail -1
  done
  "$sim" run "$d/scenarios/e6-indoor-wall.yaml" --jobs "$jobs" --quiet --no-plots --no-replay --out "$d/e6-indoor-wall" | tail -1
  echo "== $v done"
done
