#!/usr/bin/env python3
"""Browser test of replay.html (docs/scenarios.md, "replay.html").

Runs vcore-sim on a small scenario with --out, opens DIR/replay.html in
headless Chromium scrubbed to a time (replay.html#t=T&trial=K) and checks:
  - no console message and no page error (the page reports errors in its
    DOM: body[data-status], #errors; Chromium's stderr carries console
    lines as "CONSOLE");
  - the page's drone positions at T are series.json's, linearly
    interpolated here, and their pixels follow the documented projection
    (computed here from the world bounds and the canvas size);
  - the screenshot is drawn (not blank) and shows each drone's colour at
    its pixel in the top and side views and obstacle grey at a cylinder;
  - t = 0 puts the drones at their starts (the scrub moves them), and
    play=1 advances the time by itself;
  - events of the search kinds (added to a copy of the data) are listed
    and drawn where they happened;
  - the bare template (no data) reports an error instead of drawing.
A missing chromium is a failure (scripts/install-deps.sh installs it).
Standard library only (PNG decoded with zlib).
"""
import argparse
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

WINDOW = (1000, 1400)
# The page's palette (scripts/replay.html COLORS) and obstacle grey.
COLORS = [(0x1F, 0x77, 0xB4), (0xFF, 0x7F, 0x0E), (0x2C, 0xA0, 0x2C), (0xD6, 0x27, 0x28)]
OBSTACLE = (0x8A, 0x8A, 0x8A)
MARGIN = {"top": 20, "side": 10}  # projection margins, px


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    fail("chromium not found: install Debian's chromium package (bash scripts/install-deps.sh); "
         "this test does not skip")


def chromium(exe, url, mode, profile):
    args = [exe, "--headless=new", "--disable-gpu", "--no-first-run", "--hide-scrollbars",
            "--force-device-scale-factor=1", "--window-size=%d,%d" % WINDOW, "--enable-logging=stderr", "--v=0",
            "--user-data-dir=" + profile, "--run-all-compositor-stages-before-draw", "--virtual-time-budget=2000"]
    if os.geteuid() == 0:
        args.append("--no-sandbox")  # Chromium refuses to run as root inside its sandbox
    args += mode + [url]
    r = subprocess.run(args, capture_output=True, text=True, timeout=120)
    console = [l for l in r.stderr.splitlines() if ":CONSOLE" in l]
    if console:
        fail("console output of %s:\n%s" % (url, "\n".join(console)))
    if r.returncode != 0:
        fail("chromium exited %d on %s:\n%s" % (r.returncode, url, r.stderr[-2000:]))
    return r.stdout


def dump_dom(exe, url, profile):
    html = chromium(exe, url, ["--dump-dom"], profile)
    m = re.search(r'<body[^>]*data-status="([a-z]+)"', html)
    status = m.group(1) if m else None
    errors = re.search(r'<div id="errors">(.*?)</div>', html, re.S)
    state = re.search(r'<pre id="state">(.*?)</pre>', html, re.S)
    st = json.loads(state.group(1).replace("&quot;", '"').replace("&amp;", "&")) if state and state.group(1) else None
    dump_dom.html = html
    return status, (errors.group(1).strip() if errors else ""), st


def read_png(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail(path + " is not a PNG")
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or ctype not in (2, 6) or interlace:
                fail("unexpected PNG format depth %d type %d interlace %d" % (depth, ctype, interlace))
            bpp = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        ftype = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if ftype == 1:
                line[i] = (line[i] + a) & 255
            elif ftype == 2:
                line[i] = (line[i] + b) & 255
            elif ftype == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif ftype == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, bpp, rows


def pixel(img, x, y):
    w, h, bpp, rows = img
    if not (0 <= x < w and 0 <= y < h):
        fail("pixel (%d, %d) outside the %dx%d screenshot" % (x, y, w, h))
    return tuple(rows[y][x * bpp:x * bpp + 3])


def close(c1, c2, tol=24):
    return all(abs(a - b) <= tol for a, b in zip(c1, c2))


def interp(ts, values, t):
    if t <= ts[0]:
        return values[0]
    if t >= ts[-1]:
        return values[-1]
    for k in range(len(ts) - 1):
        if ts[k] <= t <= ts[k + 1]:
            f = (t - ts[k]) / (ts[k + 1] - ts[k])
            return [a + (b - a) * f for a, b in zip(values[k], values[k + 1])]
    fail("time %g not on the grid" % t)


def expected_pixels(trial, p, canvases):
    lo, hi = trial["world"]["bounds"]["min"], trial["world"]["bounds"]["max"]
    top, side = canvases["top"], canvases["side"]
    m = MARGIN["top"]
    s = min((top["width"] - 2 * m) / (hi[0] - lo[0]), (top["height"] - 2 * m) / (hi[1] - lo[1]))
    ox = (top["width"] - s * (hi[0] - lo[0])) / 2
    oy = (top["height"] - s * (hi[1] - lo[1])) / 2
    sz = min(s, (side["height"] - 2 * MARGIN["side"]) / (hi[2] - lo[2]))
    oz = (side["height"] - sz * (hi[2] - lo[2])) / 2
    top_px = (ox + s * (p[0] - lo[0]), top["height"] - oy - s * (p[1] - lo[1]))
    side_px = (ox + s * (p[0] - lo[0]), side["height"] - oz - sz * (p[2] - lo[2]))
    return top_px, side_px, s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--vcore-sim", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--template", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--trial", type=int, default=1)
    ap.add_argument("--time", type=float, default=4.5)
    a = ap.parse_args()
    exe = find_chromium()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    out = os.path.join(a.work, "run")
    r = subprocess.run([a.vcore_sim, "run", a.scenario, "--out", out, "--quiet", "--no-plots"],
                       capture_output=True, text=True, timeout=240)
    if r.returncode != 0:
        fail("vcore-sim failed (%d): %s" % (r.returncode, r.stderr))
    page = os.path.join(out, "replay.html")
    if not os.path.exists(page):
        fail("vcore-sim wrote no replay.html: " + r.stderr)
    with open(page, encoding="utf-8") as f:
        html = f.read()
    if re.search(r'<script[^>]+src=|<link[^>]+href=|https?://', html):
        fail("replay.html refers to another file or the network")
    with open(os.path.join(out, "series.json"), encoding="utf-8") as f:
        series = json.load(f)
    trial = next(tr for tr in series["trial_series"] if tr["trial"] == a.trial)
    profile = tempfile.mkdtemp(prefix="chromium-", dir=a.work)
    url = "file://%s#t=%g&trial=%d" % (page, a.time, a.trial)

    status, errors, state = dump_dom(exe, url, profile)
    if status != "ok" or errors:
        fail("page status %s, errors: %s" % (status, errors))
    if abs(state["t"] - a.time) > 1e-9 or state["trial"] != a.trial:
        fail("page is at t=%s trial %s, asked for t=%g trial %d" % (state["t"], state["trial"], a.time, a.trial))
    canv = state["canvases"]
    expected = []
    for d in state["drones"]:
        i = d["id"]
        p = interp(trial["t"], trial["drones"][i]["position"], a.time)
        if max(abs(x - y) for x, y in zip(p, d["position"])) > 1e-6:
            fail("drone %d at %s on the page, series.json says %s" % (i, d["position"], p))
        top_px, side_px, scale = expected_pixels(trial, p, canv)
        for view, want in (("top", top_px), ("side", side_px)):
            got = d[view]
            if abs(got[0] - want[0]) > 0.5 or abs(got[1] - want[1]) > 0.5:
                fail("drone %d drawn at %s in the %s view, expected %s" % (i, got, view, want))
        expected.append((i, top_px, side_px))
    if len(expected) != len(trial["drones"]):
        fail("page shows %d drones, series.json has %d" % (len(expected), len(trial["drones"])))
    print("dom: t=%g trial %d, %d drones at series.json positions and projected pixels" %
          (a.time, a.trial, len(expected)))

    shot = os.path.join(a.work, "replay.png")
    chromium(exe, url, ["--screenshot=" + shot], profile)
    img = read_png(shot)
    # drawn, not blank: the top view has many non-white pixels and colours
    c = canv["top"]
    colours, inked, total = set(), 0, 0
    for y in range(int(c["top"]), int(c["top"] + c["height"]), 2):
        for x in range(int(c["left"]), int(c["left"] + c["width"]), 2):
            px = pixel(img, x, y)
            total += 1
            colours.add(px)
            inked += px != (255, 255, 255)
    if inked < 0.01 * total or len(colours) < 8:
        fail("top view looks blank: %d of %d pixels drawn, %d colours" % (inked, total, len(colours)))
    for name in ("side", "edev", "speed"):
        cc = canv[name]
        ink = sum(pixel(img, x, y) != (255, 255, 255)
                  for y in range(int(cc["top"]), int(cc["top"] + cc["height"]), 3)
                  for x in range(int(cc["left"]), int(cc["left"] + cc["width"]), 3))
        if ink < 50:
            fail("%s canvas looks blank (%d pixels drawn)" % (name, ink))
    # each drone's colour at its pixel (drones drawn later may cover earlier ones)
    radius = 6
    checked, checked_top = 0, 0
    for k, (i, top_px, side_px) in enumerate(expected):
        for view, (x, y) in (("top", top_px), ("side", side_px)):
            covered = any(((e[1 if view == "top" else 2][0] - x) ** 2 + (e[1 if view == "top" else 2][1] - y) ** 2)
                          < (2 * radius + 2) ** 2 for e in expected[k + 1:])
            if covered:
                continue
            X, Y = int(round(canv[view]["left"] + x)), int(round(canv[view]["top"] + y))
            got = pixel(img, X, Y)
            if not close(got, COLORS[i % len(COLORS)]):
                fail("%s view: pixel (%d, %d) of drone %d is %s, expected its colour %s" %
                     (view, X, Y, i, got, COLORS[i % len(COLORS)]))
            checked += 1
            checked_top += view == "top"
    if checked_top < len(expected):
        fail("only %d of %d drones could be checked in the top view (they overlap at t=%g)" %
             (checked_top, len(expected), a.time))
    # obstacle grey at the first cylinder's centre in the top view
    cyl = trial["world"]["cylinders"][0]
    (cx, cy), _, _ = expected_pixels(trial, [cyl["center"][0], cyl["center"][1], 0.0], canv)
    if all((cx - e[1][0]) ** 2 + (cy - e[1][1]) ** 2 > (radius + 9) ** 2 for e in expected):
        got = pixel(img, int(round(canv["top"]["left"] + cx)), int(round(canv["top"]["top"] + cy)))
        if not close(got, OBSTACLE):
            fail("cylinder centre pixel is %s, expected obstacle grey %s" % (got, OBSTACLE))
    print("screenshot: drawn (%d colours), %d drone discs in their colours, obstacle drawn" % (len(colours), checked))

    # t = 0: the drones at their starts
    status, errors, state0 = dump_dom(exe, "file://%s#t=0&trial=%d" % (page, a.trial), profile)
    if status != "ok":
        fail("page at t=0: %s %s" % (status, errors))
    for d in state0["drones"]:
        start = trial["drones"][d["id"]]["position"][0]
        if max(abs(x - y) for x, y in zip(start, d["position"])) > 1e-6:
            fail("t=0: drone %d at %s, its start is %s" % (d["id"], d["position"], start))
        moved = max(abs(x - y) for x, y in zip(d["top"], state["drones"][d["id"]]["top"]))
        if moved < 5:
            fail("drone %d moved only %.1f px between t=0 and t=%g" % (d["id"], moved, a.time))
    print("scrub: t=0 puts every drone at its start")

    # play: from t=1 with play=1 the page advances on its own
    status, errors, statep = dump_dom(exe, "file://%s#t=1&trial=%d&play=1" % (page, a.trial), profile)
    if status != "ok" or not (statep["t"] > 1.0 + 1e-6) or "pause</button>" not in dump_dom.html:
        fail("play=1 from t=1: status %s, t=%s, errors %s" % (status, statep and statep["t"], errors))
    print("play: advanced to t=%.2f s" % statep["t"])

    # events: a copy of the run with search events added (the kinds the
    # runner does not record yet) draws them without an error, lists them,
    # and puts the guide point's star (filled, the drone's colour) and the
    # boundary point's triangle (outline, #0070c0) at their places
    with open(os.path.join(out, "series.json"), encoding="utf-8") as f:
        series2 = json.load(f)
    tr2 = next(tr for tr in series2["trial_series"] if tr["trial"] == a.trial)
    guide = {"t": 1.0, "drone": 2, "other": -1, "position": [14.0, -5.0, 1.0], "kind": "guide_point"}
    bpoint = {"t": 1.5, "drone": 1, "other": -1, "position": [2.0, 5.0, 1.0], "kind": "boundary_point"}
    tr2["events"] += [{"t": 0.5, "drone": 0, "other": -1, "position": [9.0, 0.0, 1.0], "kind": "large_obstacle"},
                      guide, bpoint]
    with open(a.template, encoding="utf-8") as f:
        template = f.read()
    data = json.dumps({"body_radius": 0.2, "runs": [], "series": series2}).replace("<", "\\u003c")
    page2 = os.path.join(a.work, "events.html")
    with open(page2, "w", encoding="utf-8") as f:
        f.write(template.replace("@VCORE_REPLAY_DATA@", data, 1))
    url2 = "file://%s#t=%g&trial=%d" % (page2, a.time, a.trial)
    status, errors, state2 = dump_dom(exe, url2, profile)
    html2 = dump_dom.html
    if status != "ok" or errors:
        fail("page with search events: status %s, errors: %s" % (status, errors))
    for label in ("large obstacle declared", "ALAS guide point", "boundary point p_b"):
        if label not in html2:
            fail("the info panel does not list '%s'" % label)
    shot2 = os.path.join(a.work, "events.png")
    chromium(exe, url2, ["--screenshot=" + shot2], profile)
    img2 = read_png(shot2)
    canv2 = state2["canvases"]
    (gx, gy), _, _ = expected_pixels(tr2, guide["position"], canv2)
    got = pixel(img2, int(round(canv2["top"]["left"] + gx)), int(round(canv2["top"]["top"] + gy)))
    if not close(got, COLORS[2]):
        fail("guide point star at (%d, %d) is %s, expected drone 2's colour" % (gx, gy, got))
    (bx, by), _, _ = expected_pixels(tr2, bpoint["position"], canv2)
    near = [pixel(img2, int(canv2["top"]["left"] + bx) + dx, int(canv2["top"]["top"] + by) + dy)
            for dx in range(-9, 10) for dy in range(-9, 10)]
    if not any(close(c, (0x00, 0x70, 0xC0), 40) for c in near):
        fail("no boundary point marker near (%d, %d)" % (bx, by))
    print("events: listed, guide point and boundary point drawn at their places")

    # the bare template says it has no data
    status, errors, _ = dump_dom(exe, "file://" + os.path.abspath(a.template), profile)
    if status != "error" or "no data" not in errors:
        fail("the bare template did not report its missing data: %s %s" % (status, errors))
    print("template without data: reports it")
    print("PASS")


if __name__ == "__main__":
    main()
