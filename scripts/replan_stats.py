#!/usr/bin/env python3
"""Pool the replan CPU times of every trial (successful or not) of the given
results.json files (vcore-sim run --out DIR): median, p99 (nearest rank),
max and count, plus max_stall_s and failed_replans over the trials.

    python3 scripts/replan_stats.py out/experiments/e3-*/results.json
"""
import json
import math
import sys


def pct(v, q):
    if not v:
        return float("nan")
    v = sorted(v)
    return v[max(0, math.ceil(q * len(v)) - 1)]


def main(paths):
    samples, stalls, failed = [], [], []
    for p in paths:
        with open(p) as f:
            d = json.load(f)
        for r in d["runs"]:
            samples += [x for x in r.get("replan_ms_samples", []) if x is not None]
            stalls.append(r.get("max_stall_s") or 0.0)
            failed.append(r.get("failed_replans") or 0)
    if not samples:
        print("no replan samples (results.json written before replan_ms_samples existed?)")
        return 1
    med = sorted(samples)[len(samples) // 2]
    print(f"files {len(paths)}  trials {len(stalls)}  replans {len(samples)}")
    print(f"replan_ms  median {med:.4f}  p99 {pct(samples, 0.99):.3f}  max {max(samples):.3f}")
    print(f"max_stall_s  median {sorted(stalls)[len(stalls) // 2]:.2f}  max {max(stalls):.2f}"
          f"  trials over 5 s: {sum(1 for s in stalls if s >= 5.0)}")
    print(f"failed_replans  median {sorted(failed)[len(failed) // 2]}  max {max(failed)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
