#!/usr/bin/env bash
# Loaded DDS flights: ROUNDS x PARALLEL flights of a scenario over DDS
# (`vcore-sim run --transport dds`), PARALLEL at once on their own domains,
# with HOGS busy loops sharing the machine the whole time; one line per
# flight: success, failure, minimum obstacle clearance, slowest node step.
# What docs/performance.md ("Under load") used to look for the hog test's
# CI failure.
#
#   bash scripts/dds-stress.sh [ROUNDS] [PARALLEL] [HOGS] [TIME_SCALE] [SCENARIO]
#   (defaults 4 2 2 1 tests/dds/scenarios/e4-wall-8.yaml; VCORE_SIM picks the binary)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
rounds="${1:-4}"; parallel="${2:-2}"; hogs="${3:-2}"; scale="${4:-1}"
scenario="${5:-$here/tests/dds/scenarios/e4-wall-8.yaml}"
sim="${VCORE_SIM:-$here/build/apps/vcore-sim}"
out="${TMPDIR:-/tmp}/vcore-dds-stress"
mkdir -p "$out"
hog_pids=()
for _ in $(seq "$hogs"); do (while :; do :; done) & hog_pids+=($!); done
trap 'kill "${hog_pids[@]}" 2>/dev/null || true' EXIT
for r in $(seq "$rounds"); do
  pids=()
  for p in $(seq "$parallel"); do
    d="$out/r$r-p$p"
    rm -rf "$d"
    timeout -s KILL 200 "$sim" run "$scenario" --transport dds --domain $((200 + p)) --time-scale "$scale" \
      --log-level info --no-plots --quiet --out "$d" > "$d.log" 2>&1 &
    pids+=($!)
  done
  for i in "${!pids[@]}"; do
    wait "${pids[$i]}" || true
    d="$out/r$r-p$((i + 1))"
    python3 - "$d" <<'PY'
import json, sys
d = sys.argv[1]
try:
    r = json.load(open(d + "/results.json"))["runs"][0]
    n = json.load(open(d + "/nodes.json"))
except (OSError, ValueError, KeyError, IndexError) as e:
    print(d, "no results:", e)
    sys.exit(0)
print(d, "success" if r["success"] else "FAILED", r.get("failure_detail") or "-",
      "min_clearance %.3f" % r["min_obstacle_clearance"],
      "slowest_step %.3f s" % max(x["max_step_latency_s"] for x in n))
PY
  done
done
