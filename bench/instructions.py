#!/usr/bin/env python3
"""Instructions per step of the agent and the plant, and per run of
kairos-sim, for several builds, counted by valgrind's callgrind. Counts, not
seconds: they repeat whatever else the machine is doing, so ratios between
builds measured this way are not noise (they leave out cache and branch
effects, which `compare_builds.py`'s alternated wall times include).

    instructions.py --bin OLD/bin --bin NEW/bin [--scenarios DIR] [--json OUT]

Every figure comes from whole kairos-sim runs of fixed scenarios, so two
builds that step the same trajectory count the same steps (the micro
benchmarks' loops run as many iterations as the time allows, and their
agent benchmarks advance time each iteration: their per-call averages covered
different stretches of a run for different builds). The runs, with the same
scenario files for every build (DIR, default this checkout's
deploy/scenarios):

  paper-baseline.yaml, 60 s   the whole process and its stepping thread;
                              FollowerController::step with a fixed critic
                              and Plant::step, per call
  paper-learned.yaml, 60 s    FollowerController::step of the shipped
                              certified learner, per call

paper.yaml's literal law is not among them: as shipped its critics fall back
within 0.4 s (so its steps are fixed-critic steps), and with the health
limits lifted (BM_AgentStep_Learning's case) the diverging critic costs
~0.95 M instructions a step in the closed loop, a pathology, not a figure.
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
AGENT = "kairos::agent::FollowerController::step("
PLANT = "kairos::plant::Plant::step("


def callgrind(cmd, out):
    r = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--separate-threads=yes", *cmd],
                       capture_output=True, text=True, timeout=1800)
    if r.returncode != 0:
        own = "\n".join(line for line in r.stderr.splitlines() if not line.startswith("=="))  # not valgrind's
        raise RuntimeError(f"{' '.join(cmd)} under callgrind exited {r.returncode}:\n{own[-2000:]}")
    return sorted(p for p in glob.glob(out + "-*") if os.path.getsize(p) > 0)


def totals(path):
    """PROGRAM TOTALS of one callgrind file."""
    text = subprocess.run(["callgrind_annotate", path], capture_output=True, text=True).stdout
    m = re.search(r"^\s*([\d,]+)\s.*PROGRAM TOTALS", text, re.M)
    return int(m.group(1).replace(",", "")) if m else 0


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


def sim(bin_dir, scenario, sets, work, tag):
    """The callgrind files of one kairos-sim run, one per thread, the stepping thread first."""
    cmd = [os.path.join(bin_dir, "kairos-sim"), "--scenario", scenario, "--out", os.path.join(work, tag), "--no-plots", "-q"]
    for s in sets:
        cmd += ["--set", s]
    files = callgrind(cmd, os.path.join(work, tag + ".out"))
    stepping = [p for p in files if "kairos::sim::Simulation::step(" in
                subprocess.run(["callgrind_annotate", "--inclusive=yes", p], capture_output=True, text=True).stdout]
    if len(stepping) != 1:
        raise RuntimeError(f"{tag}: {len(stepping)} of {len(files)} threads step the simulation (expected one)")
    return stepping + [p for p in files if p not in stepping]


def measure(bin_dir, scenarios, work):
    row = {}
    files = sim(bin_dir, os.path.join(scenarios, "paper-baseline.yaml"), [], work, "baseline")
    row["kairos-sim 60 s paper-baseline, whole process"] = float(sum(totals(p) for p in files))
    row["kairos-sim 60 s paper-baseline, stepping thread"] = float(totals(files[0]))
    row["agent step, fixed critic (paper-baseline)"] = per_call(files[0], AGENT)
    row["plant step (paper-baseline, 4 followers)"] = per_call(files[0], PLANT)
    try:  # an older build may refuse this checkout's paper-learned.yaml (newer learning keys)
        files = sim(bin_dir, os.path.join(scenarios, "paper-learned.yaml"), [], work, "learned")
        row["agent step, certified learner (paper-learned)"] = per_call(files[0], AGENT)
    except RuntimeError as e:
        print(f"instructions.py: {bin_dir}: no certified-learner figure: {str(e).strip().splitlines()[-1]}", file=sys.stderr)
        row["agent step, certified learner (paper-learned)"] = None
    return row


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", action="append", required=True, help="a build's bin directory (repeat; the first is the base)")
    p.add_argument("--scenarios", default=os.path.join(HERE, "..", "deploy", "scenarios"),
                   help="the scenario files every build runs (default: this checkout's deploy/scenarios)")
    p.add_argument("--json", help="write the table here too")
    a = p.parse_args()
    for b in a.bin:
        if not os.access(os.path.join(b, "kairos-sim"), os.X_OK):
            sys.exit(f"instructions.py: {b} has no kairos-sim")
    for name in ("paper-baseline.yaml", "paper-learned.yaml"):
        if not os.path.isfile(os.path.join(a.scenarios, name)):
            sys.exit(f"instructions.py: {a.scenarios} has no {name}")
    rows = {}
    for b in a.bin:
        with tempfile.TemporaryDirectory() as work:
            print(f"instructions.py: counting {b} ...", file=sys.stderr)
            try:
                rows[b] = measure(b, a.scenarios, work)
            except RuntimeError as e:
                sys.exit(f"instructions.py: {b}: {e}")
    base = rows[a.bin[0]]
    print("| figure | " + " | ".join(a.bin) + " |")
    print("|---|" + "---|" * len(a.bin))
    for name in base:
        cells = ["—" if rows[b][name] is None else f"{rows[b][name]:,.0f}" +
                 ("" if base[name] is None else f" ({base[name] / rows[b][name]:.2f}x)") for b in a.bin]
        print(f"| {name} | " + " | ".join(cells) + " |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
