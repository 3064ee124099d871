#!/usr/bin/env bash
# "Links and faults" of docs/experiments.md: E3 and E4 over lossy, delayed
# links, with clock skew, and with one drone silent or down at three times.
# Usage: scripts/run-links.sh [OUT_DIR] [TRIALS]
# VCORE_LINKS_ADDITIONS="{quiet_paths: false}" sets planner.additions in
# every variant (the ablation of the lost-link additions, which act only
# when messages stop).
# The variants are the repository's scenario files with their `comms`
# block replaced and a `faults` list added (written to OUT/scenarios/, so
# every run can be repeated with its own file). About 5 min on 2 cores
# (2026-12-17; 30 min on the planner of 2026-12-16).
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
sim="${VCORE_SIM:-$here/build/apps/vcore-sim}"
out="${1:-$here/out/links}"
trials="${2:-30}"
jobs="${VCORE_JOBS:-2}"
mkdir -p "$out/scenarios"

# variant NAME BASE LATENCY_MS DROP SKEW_MS [FAULT_YAML [DETECT_DRONES]]: writes OUT/scenarios/NAME.yaml
variant() {
  python3 - "$here/scenarios/$2" "$out/scenarios/$1.yaml" "$1" "$3" "$4" "$5" "${6:-}" "${7:-}" "${VCORE_LINKS_ADDITIONS:-}" <<'EOF'
import re, sys
src, dst, name, lat, drop, skew, fault, detect, additions = sys.argv[1:10]
text = open(src).read()
if additions:
    text, n = re.subn(r"(?m)^planner:[ \t]*\n", f"planner:\n  additions: {additions}\n", text)
    if n != 1:
        sys.exit(f"{src}: expected one planner block")
comms = f"comms:\n  latency_ms: {lat}\n  drop_rate: {drop}\n  clock_skew_ms: {skew}\n"
text, n = re.subn(r"(?m)^comms:\n(?:  .*\n)*", comms, text)
if n != 1:
    sys.exit(f"{src}: expected one comms block")
text = re.sub(r"(?m)^name: .*$", f"name: {name}", text)
if fault:
    text += "\nfaults:\n  - " + fault + "\n"
if detect:
    text, n = re.subn(r"(?m)^sensor:\n", f"sensor:\n  detect_drones: {detect}\n", text)
    if n != 1:
        text += f"\nsensor:\n  detect_drones: {detect}\n"
open(dst, "w").write(text)
EOF
}
run() {  # NAME [flags...]
  local name="$1"; shift
  echo "== $name: vcore-sim run $out/scenarios/$name.yaml --trials $trials $*" | tee -a "$out/commands.txt"
  "$sim" run "$out/scenarios/$name.yaml" --trials "$trials" --jobs "$jobs" --quiet --no-plots \
    --out "$out/$name" "$@" 2>&1 | tail -1
}

variant e3-ideal e3-forest.yaml 0 0.0 0 && run e3-ideal
variant e3-l80-d20 e3-forest.yaml 80 0.2 0 && run e3-l80-d20
variant e3-l200-d30 e3-forest.yaml 200 0.3 0 && run e3-l200-d30
variant e3-skew50 e3-forest.yaml 0 0.0 50 && run e3-skew50
for w in 8 12; do
  variant "e4-$w-ideal" "e4-wall-$w.yaml" 0 0.0 0 && run "e4-$w-ideal"
  variant "e4-$w-l100-d20" "e4-wall-$w.yaml" 100 0.2 0 && run "e4-$w-l100-d20"
done
# One drone lost: drone 1 (inner) silent or down at three times of the flight
# (E3: start of the forest, its middle, its end; E4: before, at, after the wall).
for kind in silent down; do
  for at in 3 10 18; do
    variant "e3-$kind-$at" e3-forest.yaml 0 0.0 0 "{drone: 1, at: $at, kind: $kind}" && run "e3-$kind-$at"
  done
  for at in 2 5 9; do
    variant "e4-8-$kind-$at" e4-wall-8.yaml 0 0.0 0 "{drone: 1, at: $at, kind: $kind}" && run "e4-8-$kind-$at"
  done
done
# The core planner (drone 0) down before it sends anything.
variant e3-down0-0 e3-forest.yaml 0 0.0 0 "{drone: 0, at: 0, kind: down}" && run e3-down0-0
# The silent drone again, with cameras that see the other drones
# (sensor.detect_drones: every drone avoids a silent one where it sees it).
for at in 3 10 18; do
  variant "e3-silent-$at-seen" e3-forest.yaml 0 0.0 0 "{drone: 1, at: $at, kind: silent}" true && run "e3-silent-$at-seen"
done
for at in 2 5 9; do
  variant "e4-8-silent-$at-seen" e4-wall-8.yaml 0 0.0 0 "{drone: 1, at: $at, kind: silent}" true && run "e4-8-silent-$at-seen"
done
python3 "$here/scripts/links_table.py" "$out" | tee "$out/table.md"
