#!/usr/bin/env python3
"""Table of the "Links and faults" runs (scripts/run-links.sh): one row per
OUT/<run>/results.json, in command order (OUT/commands.txt)."""
import json
import os
import sys


def fmt(x, nd=2):
    return "-" if x is None else f"{x:.{nd}f}"


def main(out):
    names = []
    with open(os.path.join(out, "commands.txt")) as f:
        for line in f:
            if line.startswith("== "):
                n = line[3:].split(":", 1)[0]
                if n not in names:
                    names.append(n)
    print("| run | success % | n | others arrived % | traj time s | e_dev m | max_stall_s median / max | "
          "failures | dropped | re-sends (traj / core) | relays | stale / lost neighbours | core timeouts |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n in names:
        p = os.path.join(out, n, "results.json")
        if not os.path.exists(p):
            print(f"| {n} | (missing) |")
            continue
        r = json.load(open(p))
        s = r["summary"]
        c = s.get("counters", {})
        arr = s.get("unfaulted_arrival_rate")
        fails = ", ".join(f"{k} {v}" for k, v in s.get("failures", {}).items()) or "-"
        ms = s.get("max_stall_s", {})
        print(f"| {n} | {100 * s['success_rate']:.1f} | {s['successful_trials']}/{r['trials']} | "
              f"{'-' if arr is None else f'{100 * arr:.1f}'} | {fmt(s.get('traj_time'), 1)} | {fmt(s.get('e_dev'))} | "
              f"{fmt(ms.get('median'), 1)} / {fmt(ms.get('max'), 1)} | {fails} | {c.get('dropped', 0)} | "
              f"{c.get('trajectory_resends', 0)} / {c.get('core_resends', 0)} | {c.get('core_relays', 0)} | "
              f"{c.get('neighbours_stale', 0)} / {c.get('neighbours_lost', 0)} | {c.get('core_timeouts', 0)} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/links")
