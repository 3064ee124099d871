"""Command-line contract of vcore-sim (docs/scenarios.md, "Command line"):
exit status 2 with file, line and field for bad input; the same seed gives
the same results.json apart from timings with any --jobs and --threads."""
import json
import os
import subprocess
import sys
import tempfile

sim, here = sys.argv[1], sys.argv[2]
failures = []
checks = 0


def run(*args):
    return subprocess.run([sim, *args], capture_output=True, text=True, timeout=600)


def expect_bad(args, needles):
    global checks
    checks += 1
    p = run(*args)
    if p.returncode != 2:
        failures.append(f"{args}: exit {p.returncode}, expected 2; stderr: {p.stderr.strip()}")
    for n in needles:
        if n not in p.stderr:
            failures.append(f"{args}: stderr lacks {n!r}: {p.stderr.strip()}")


bad_key = os.path.join(here, "bad-unknown-key.yaml")
expect_bad(["run", bad_key, "--quiet"], ["bad-unknown-key.yaml:7", "max_sped"])
expect_bad(["run", os.path.join(here, "bad-body-radius.yaml"), "--quiet"], ["bad-body-radius.yaml:6", "body_radius"])
expect_bad(["run", os.path.join(here, "bad-fault-kind.yaml"), "--quiet"],
           ["bad-fault-kind.yaml:9", "faults[1].kind", "crashed"])
expect_bad(["run", os.path.join(here, "bad-fault-drone.yaml"), "--quiet"],
           ["bad-fault-drone.yaml:8", "faults[0].drone", "not in the swarm"])
short = os.path.join(here, "short-forest.yaml")
expect_bad(["run", short, "--method", "nope", "--quiet"], ["--method", "nope"])
expect_bad(["run", short, "--speed", "-1", "--quiet"], ["--speed"])
expect_bad(["run", os.path.join(here, "does-not-exist.yaml"), "--quiet"], ["does-not-exist.yaml"])
expect_bad(["run", short, "--no-such-flag"], [])
expect_bad(["run", short, "--threads", "0", "--quiet"], ["--threads"])

# list-methods names every method.
checks += 1
p = run("list-methods")
for m in ("vcore", "ego_swarm", "ego_formation"):
    if p.returncode != 0 or m not in p.stdout:
        failures.append(f"list-methods lacks {m}: {p.stdout}")

TIMING = {"replan_ms", "replan_ms_samples", "solution_ms", "version"}


def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in TIMING}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x


results = []
with tempfile.TemporaryDirectory() as tmp:
    for jobs, threads in (("1", "1"), ("3", "1"), ("2", "3")):
        out = os.path.join(tmp, "j" + jobs + "t" + threads)
        p = run("run", short, "--jobs", jobs, "--threads", threads, "--out", out, "--quiet", "--no-plots")
        if p.returncode != 0:
            failures.append(f"run --jobs {jobs} --threads {threads}: exit {p.returncode}: {p.stderr}")
            continue
        with open(os.path.join(out, "results.json")) as f:
            results.append(strip(json.load(f)))
checks += 3
if len(results) == 3:
    if results[0] != results[1]:
        failures.append("results.json differs between --jobs 1 and --jobs 3 (timings stripped)")
    if results[0] != results[2]:
        failures.append("results.json differs between --threads 1 and --jobs 2 --threads 3 (timings stripped)")
    if len(results[0]["runs"]) != 3 or [r["seed"] for r in results[0]["runs"]] != [5, 6, 7]:
        failures.append(f"trial seeds are not seed + k: {[r['seed'] for r in results[0]['runs']]}")

for f in failures:
    print("FAIL:", f)
print(f"cli: {max(0, checks - len(failures))} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
