#!/usr/bin/env python3
"""Example 07: read what `vcore-sim run SCENARIO --out DIR` wrote, in Python
(standard library only). Layout of the files: docs/scenarios.md, "Output files".

    vcore-sim run examples/07_two_drones.yaml --out out/ex07
    python3 examples/07_read_results.py out/ex07

Prints one line per trial from results.json, the run's summary, and from
series.json each trial's closest approach of two drones; checks that the
summary agrees with the trials (exit 1 if not).
"""
import json
import math
import os
import sys


def main(out_dir):
    with open(os.path.join(out_dir, "results.json")) as f:
        results = json.load(f)
    with open(os.path.join(out_dir, "series.json")) as f:
        series = json.load(f)

    print("%s / %s, %d trial(s) from seed %d" % (results["scenario"], results["method"], results["trials"],
                                                  results["seed"]))
    print("trial  outcome            traj len (m)  e_dev (m)  traj time (s)  replans")
    runs = results["runs"]  # one per trial, sorted by trial index
    for r in runs:
        outcome = "success" if r["success"] else r["failure"]
        fmt = lambda x: "-" if x is None else "%.2f" % x  # null: not finite (e.g. traj_time of a failure)
        print("%5d  %-17s  %12s  %9s  %13s  %7d" % (r["trial"], outcome, fmt(r["traj_length"]), fmt(r["e_dev"]),
                                                     fmt(r["traj_time"]), r["replan_ms"]["count"]))
    s = results["summary"]
    fmt = lambda x: "-" if x is None else "%.2f" % x
    print("summary: success %.0f %%, traj length %s m, e_dev %s m, replan ms median %s / max %s" % (
        100 * s["success_rate"], fmt(s["traj_length"]), fmt(s["e_dev"]), fmt(s["replan_ms"]["median"]),
        fmt(s["replan_ms"]["max"])))

    # series.json: 10 Hz samples per trial: t, drones[i].position / speed / e_dev, events.
    for tr in series["trial_series"]:
        pos = [d["position"] for d in tr["drones"]]
        closest = min(math.dist(pos[i][k], pos[j][k]) for k in range(len(tr["t"]))
                      for i in range(len(pos)) for j in range(i))
        peak = max(max(d["speed"]) for d in tr["drones"])
        print("trial %d: %d samples over %.1f s, closest pair %.2f m, top speed %.2f m/s, %d event(s)" % (
            tr["trial"], len(tr["t"]), tr["t"][-1], closest, peak, len(tr["events"])))

    # The summary is made of the trials: success over all, means over the successful ones.
    ok = [r for r in runs if r["success"]]
    problems = []
    if abs(s["success_rate"] - len(ok) / len(runs)) > 1e-12:
        problems.append("success_rate %s, but %d of %d trials succeeded" % (s["success_rate"], len(ok), len(runs)))
    if ok:
        mean = sum(r["traj_length"] for r in ok) / len(ok)
        if abs(mean - s["traj_length"]) > 1e-9 * max(1.0, mean):
            problems.append("summary traj_length %s, mean of the successful trials %s" % (s["traj_length"], mean))
    if len(series["trial_series"]) != min(len(runs), 100):
        problems.append("series.json holds %d trials, results.json %d" % (len(series["trial_series"]), len(runs)))
    for p in problems:
        print("inconsistent: " + p)
    return 1 if problems or not ok else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
