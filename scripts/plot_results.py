#!/usr/bin/env python3
"""Figures of one vcore-sim trial.

    plot_results.py DIR [--trial K] [--out OUTDIR]
    plot_results.py --table DIR [DIR ...]    (markdown table of several runs, no matplotlib needed)

Reads DIR/results.json and DIR/series.json (written by vcore-sim --out DIR)
and writes, for trial K (default: the first trial in series.json):

  OUTDIR/topview.png  obstacles, bounds, each drone's executed path, the
                      reference core path (and the core the planners used,
                      when recorded), starts, goals, collisions marked
  OUTDIR/edev.png     e_dev of each drone over time (eq. 7 against the
                      reference core, like the paper's Fig. 9)
  OUTDIR/speed.png    speed of each drone over time

OUTDIR defaults to DIR. Needs matplotlib (Debian: python3-matplotlib); if
the python3 found first lacks it, the script re-runs itself with
/usr/bin/python3. Exit status 0 on success, 1 on error.

series.json layout (one entry per trial in "trial_series"):
  {"trial", "seed", "success", "failure" (name or null), "failure_time",
   "core_end_time", "t": [s...] (10 Hz),
   "world": {"bounds": {"min": [x,y,z], "max": [x,y,z]},
             "cylinders": [{"center": [x,y], "radius", "height"}],
             "boxes": [{"center": [x,y,z], "size": [sx,sy,sz], "yaw_deg"}]},
   "goals": [[x,y,z]...], "reference_core": [[x,y,z]...] (at t),
   "actual_core": [[x,y,z]...] or null,
   "drones": [{"position": [[x,y,z]...], "speed": [...], "e_dev": [...], "lag": [...]}],
   "events": [{"t", "drone", "other", "position": [x,y,z], "kind"}]}
"""
import argparse
import json
import math
import os
import sys


def _import_matplotlib():
    try:
        import matplotlib
    except ImportError:
        system = "/usr/bin/python3"
        if os.path.exists(system) and os.path.realpath(sys.executable) != os.path.realpath(system) \
                and not os.environ.get("VCORE_PLOT_REEXEC"):
            os.environ["VCORE_PLOT_REEXEC"] = "1"
            os.execv(system, [system] + sys.argv)
        sys.stderr.write("plot_results.py: matplotlib is not available (apt install python3-matplotlib)\n")
        sys.exit(1)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import patches
    return plt, patches


def _num(x):
    return float("nan") if x is None else float(x)


def _xy(points):
    xs = [_num(p[0]) if p is not None else float("nan") for p in points]
    ys = [_num(p[1]) if p is not None else float("nan") for p in points]
    return xs, ys


def _colors(plt, n):
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(i % cmap.N) for i in range(n)]


def _title(results, trial):
    status = "success" if trial.get("success") else "failure: %s" % trial.get("failure")
    return "%s / %s / %s m/s - trial %d (seed %s) - %s" % (
        results.get("scenario", "?"), results.get("method", "?"), results.get("speed", "?"),
        trial.get("trial", -1), trial.get("seed", "?"), status)


def plot_topview(plt, patches, results, trial, path):
    fig, ax = plt.subplots(figsize=(11, 7))
    world = trial.get("world") or {}
    bounds = world.get("bounds") or {}
    bmin, bmax = bounds.get("min"), bounds.get("max")
    if bmin and bmax and (bmax[0] > bmin[0] or bmax[1] > bmin[1]):
        ax.add_patch(patches.Rectangle((bmin[0], bmin[1]), bmax[0] - bmin[0], bmax[1] - bmin[1],
                                       fill=False, ec="0.4", ls="--", lw=1.0, label="bounds"))
    for c in world.get("cylinders", []):
        ax.add_patch(patches.Circle((c["center"][0], c["center"][1]), c["radius"], fc="0.55", ec="0.3", lw=0.5))
    for b in world.get("boxes", []):
        cx, cy = b["center"][0], b["center"][1]
        sx, sy = b["size"][0], b["size"][1]
        yaw = math.radians(_num(b.get("yaw_deg", 0.0)))
        c, s = math.cos(yaw), math.sin(yaw)
        corners = [(cx + c * dx - s * dy, cy + s * dx + c * dy)
                   for dx, dy in ((-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2))]
        ax.add_patch(patches.Polygon(corners, closed=True, fc="0.45", ec="0.2", lw=0.5))

    drones = trial.get("drones", [])
    colors = _colors(plt, len(drones))
    goals = trial.get("goals", [])
    for i, d in enumerate(drones):
        xs, ys = _xy(d.get("position", []))
        if not xs:
            continue
        ax.plot(xs, ys, color=colors[i], lw=1.4, label="drone %d" % i)
        ax.plot(xs[0], ys[0], "o", color=colors[i], ms=5)
        if i < len(goals):
            ax.add_patch(patches.Circle((goals[i][0], goals[i][1]), 0.5, fill=False, ec=colors[i], lw=0.8, ls=":"))
            ax.plot(goals[i][0], goals[i][1], "+", color=colors[i], ms=8)
    ref = trial.get("reference_core") or []
    if ref:
        xs, ys = _xy(ref)
        ax.plot(xs, ys, "k--", lw=1.2, label="reference core")
    act = trial.get("actual_core")
    if act:
        xs, ys = _xy(act)
        ax.plot(xs, ys, color="m", ls="-.", lw=1.2, label="virtual core (planners)")
    first = True
    for e in trial.get("events", []):
        p = e.get("position") or [float("nan")] * 3
        ax.plot(p[0], p[1], "x", color="red", ms=12, mew=2.5, label="collision / event" if first else None)
        ax.annotate("%s t=%.1f" % (e.get("kind", ""), _num(e.get("t"))), (p[0], p[1]),
                    textcoords="offset points", xytext=(6, 6), color="red", fontsize=8)
        first = False
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(_title(results, trial), fontsize=10)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _time_plot(plt, results, trial, key, ylabel, path, note):
    t = [_num(x) for x in trial.get("t", [])]
    drones = trial.get("drones", [])
    colors = _colors(plt, len(drones))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for i, d in enumerate(drones):
        ax.plot(t, [_num(v) for v in d.get(key, [])], color=colors[i], lw=1.2, label="drone %d" % i)
    core_end = trial.get("core_end_time")
    if core_end is not None:
        ax.axvline(core_end, color="k", ls="--", lw=0.8, label="core arrives")
    if not trial.get("success") and trial.get("failure_time") is not None:
        ax.axvline(trial["failure_time"], color="red", ls=":", lw=1.2, label=str(trial.get("failure")))
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(_title(results, trial) + ("\n" + note if note else ""), fontsize=9)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _fmt(x, nd=2):
    return "-" if x is None else "%.*f" % (nd, x)


def _fmt_speed(v):
    """Like the paper's tables: 1.0, 1.5, 0.75."""
    if v is None:
        return "-"
    t = "%.2f" % v
    return t[:-1] if t.endswith("0") else t


def print_table(dirs):
    """One markdown row per run directory, columns of the paper's Table I/II."""
    rows = []
    solution = False
    for d in dirs:
        with open(os.path.join(d, "results.json")) as f:
            r = json.load(f)
        s = r.get("summary", {})
        sol = (s.get("solution_ms") or {}).get("median")
        solution = solution or sol is not None
        rows.append((r, s, sol))
    head = ["scenario", "method", "speed (m/s)", "traj len (m)", "success (%)", "e_dev (m)", "traj time (s)"]
    if solution:
        head.append("solution (ms)")
    head.append("n")
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join(" --- " if h in ("scenario", "method") else " ---: " for h in head) + "|")
    for r, s, sol in rows:
        cells = [str(r.get("scenario")), str(r.get("method")), _fmt_speed(r.get("speed")), _fmt(s.get("traj_length")),
                 _fmt(100.0 * s.get("success_rate", 0.0)), _fmt(s.get("e_dev")), _fmt(s.get("traj_time"))]
        if solution:
            cells.append(_fmt(sol))
        cells.append("%s/%s" % (s.get("successful_trials", "?"), r.get("trials", "?")))
        print("| " + " | ".join(cells) + " |")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir", nargs="+", help="the --out directory of vcore-sim run (several with --table)")
    ap.add_argument("--trial", type=int, default=None, help="trial index (default: the first in series.json)")
    ap.add_argument("--out", default=None, help="where the PNGs go (default: DIR)")
    ap.add_argument("--table", action="store_true", help="print a markdown table of the runs in DIR...")
    args = ap.parse_args(argv)
    if args.table:
        try:
            return print_table(args.dir)
        except (OSError, ValueError) as e:
            sys.stderr.write("plot_results.py: %s\n" % e)
            return 1
    if len(args.dir) != 1:
        sys.stderr.write("plot_results.py: one DIR to plot (several only with --table)\n")
        return 1
    args.dir = args.dir[0]
    plt, patches = _import_matplotlib()

    try:
        with open(os.path.join(args.dir, "results.json")) as f:
            results = json.load(f)
        with open(os.path.join(args.dir, "series.json")) as f:
            series = json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write("plot_results.py: %s\n" % e)
        return 1
    trials = series.get("trial_series", [])
    if not trials:
        sys.stderr.write("plot_results.py: no trial series in %s/series.json\n" % args.dir)
        return 1
    if args.trial is None:
        trial = trials[0]
    else:
        match = [t for t in trials if t.get("trial") == args.trial]
        if not match:
            sys.stderr.write("plot_results.py: trial %d not in series.json (has %s)\n"
                             % (args.trial, [t.get("trial") for t in trials]))
            return 1
        trial = match[0]
    out = args.out or args.dir
    os.makedirs(out, exist_ok=True)
    plot_topview(plt, patches, results, trial, os.path.join(out, "topview.png"))
    _time_plot(plt, results, trial, "e_dev", "e_dev (m)", os.path.join(out, "edev.png"),
               "|u . (p_des - p)|, p_des = reference core + initial offset (eq. 7)")
    _time_plot(plt, results, trial, "speed", "speed (m/s)", os.path.join(out, "speed.png"), "")
    return 0


if __name__ == "__main__":
    sys.exit(main())
