#!/usr/bin/env python3
"""Instructions per step of the micro benchmarks, and per run of kairos-sim,
for several builds, counted by valgrind's callgrind. Counts, not seconds:
they repeat whatever else the machine is doing, so ratios between builds
measured this way are not noise (they leave out cache and branch effects,
which `compare_builds.py`'s alternated wall times include).

    instructions.py --bin OLD/bin --bin NEW/bin [--scenario FILE] [--json OUT]

For each build: instructions per call of FollowerController::step in
BM_AgentStep_FixedCritic and BM_AgentStep_Learning, of Plant::step in
BM_PlantStep, and of the whole kairos-sim process on the 60 s scenario
(and of its busiest thread, the one that steps the simulation).
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
MICRO = [("agent step, fixed critic", "BM_AgentStep_FixedCritic", "kairos::agent::FollowerController::step("),
         ("agent step, learning law", "BM_AgentStep_Learning", "kairos::agent::FollowerController::step("),
         ("plant step", "BM_PlantStep", "kairos::plant::Plant::step(")]


def callgrind(cmd, out, threads=False):
    extra = ["--separate-threads=yes"] if threads else []
    r = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *extra, *cmd],
                       capture_output=True, text=True, timeout=1800)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} under callgrind exited {r.returncode}:\n{r.stderr[-2000:]}")


def totals(path):
    """PROGRAM TOTALS of one callgrind file."""
    text = subprocess.run(["callgrind_annotate", path], capture_output=True, text=True).stdout
    m = re.search(r"^\s*([\d,]+)\s.*PROGRAM TOTALS", text, re.M)
    return int(m.group(1).replace(",", "")) if m else 0  # --separate-threads leaves an empty base file


def per_call(path, function):
    """Inclusive instructions of `function` divided by its calls."""
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--tree=caller", path],
                          capture_output=True, text=True).stdout
    calls, cost = 0, None
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if "*  " in line and function in line:
            cost = int(line.split()[0].replace(",", ""))
            j = i - 1  # the caller lines above the '*' line give the call counts
            while j >= 0 and "<" in lines[j]:
                m = re.search(r"\(([\d,]+)x\)", lines[j])
                if m:
                    calls += int(m.group(1).replace(",", ""))
                j -= 1
            break
    if cost is None or calls == 0:
        raise RuntimeError(f"{function} not found in {path}")
    return cost / calls


def measure(bin_dir, scenario, work):
    row = {}
    for name, bench, function in MICRO:
        out = os.path.join(work, f"{bench}.out")
        callgrind([os.path.join(bin_dir, "kairos-micro-bench"), f"--benchmark_filter=^{bench}$",
                   "--benchmark_min_time=0.05"], out)
        row[name] = per_call(out, function)
    out = os.path.join(work, "sim.out")
    callgrind([os.path.join(bin_dir, "kairos-sim"), "--scenario", scenario, "--out", os.path.join(work, "run"),
               "--no-plots", "-q"], out, threads=True)
    parts = [totals(p) for p in sorted(glob.glob(out + "*"))]
    row["kairos-sim, whole process"] = float(sum(parts))
    row["kairos-sim, busiest thread"] = float(max(parts))
    return row


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", action="append", required=True, help="a build's bin directory (repeat; the first is the base)")
    p.add_argument("--scenario", default=os.path.join(HERE, "..", "deploy", "scenarios", "paper-baseline.yaml"))
    p.add_argument("--json", help="write the table here too")
    a = p.parse_args()
    for b in a.bin:
        for exe in ("kairos-micro-bench", "kairos-sim"):
            if not os.access(os.path.join(b, exe), os.X_OK):
                sys.exit(f"instructions.py: {b} has no {exe}")
    rows = {}
    for b in a.bin:
        with tempfile.TemporaryDirectory() as work:
            print(f"instructions.py: counting {b} ...", file=sys.stderr)
            rows[b] = measure(b, a.scenario, work)
    base = rows[a.bin[0]]
    print("| figure | " + " | ".join(a.bin) + " |")
    print("|---|" + "---|" * len(a.bin))
    for name in base:
        cells = [f"{rows[b][name]:,.0f} ({base[name] / rows[b][name]:.2f}x)" for b in a.bin]
        print(f"| {name} | " + " | ".join(cells) + " |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
