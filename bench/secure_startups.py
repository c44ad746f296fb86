#!/usr/bin/env python3
"""Consecutive secure startups with one attempt each: how often do all of a
run's participants match the first time? (issue 15, item 3; docs/security.md)

Makes the scenario's security artifacts once (kairos-launch --make-security),
then starts the run --runs times with --security DIR --startup-attempts 1 and
a short horizon, one after the other. A start counts as matched when the run
took its first step. For each failed start it prints whom the processes were
still waiting for (their "startup: ... still waiting for" log lines), which
is the shape of the failure. One JSON line per start, a summary at the end.

    python3 bench/secure_startups.py --runs 50 [--scenario deploy/scenarios/paper-baseline.yaml] [--out runs/secure-startups]
"""
import argparse
import glob
import json
import os
import statistics
import subprocess
import sys
import time

from launchlib import launch

HERE = os.path.dirname(os.path.abspath(__file__))


def waiting_lines(run_dir):
    """The last 'still waiting' line of every process that logged one."""
    out = {}
    for log in sorted(glob.glob(os.path.join(run_dir, "logs", "*.log"))):
        last = None
        with open(log, errors="replace") as f:
            for line in f:
                if "still waiting for" in line:
                    last = line.strip()
        if last:
            out[os.path.basename(log)[:-4]] = last.split("still waiting for", 1)[1].strip()
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(HERE, "..", "build", "bin"))
    p.add_argument("--scenario", default=os.path.join(HERE, "..", "deploy", "scenarios", "paper-baseline.yaml"))
    p.add_argument("--out", default=os.path.join(HERE, "..", "runs", "secure-startups"))
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--horizon", type=float, default=0.5, help="seconds of run time per start")
    p.add_argument("--startup-timeout", type=float, default=15.0)
    p.add_argument("--domain", type=int, default=67)
    a = p.parse_args()
    if a.runs < 1:
        p.error("--runs must be at least 1")
    os.makedirs(a.out, exist_ok=True)
    launcher = os.path.join(a.bin, "kairos-launch")
    sec = os.path.join(a.out, "security")
    subprocess.run([launcher, "--scenario", a.scenario, "--make-security", sec], check=True, timeout=120,
                   stdout=subprocess.DEVNULL)
    rows = []
    with open(os.path.join(a.out, "starts.jsonl"), "w") as log:
        for k in range(a.runs):
            run_dir = os.path.join(a.out, f"start-{k}")
            cmd = [launcher, "--scenario", a.scenario, "--out", run_dir, "--no-plots", "-q", "--domain", str(a.domain),
                   "--security", sec, "--startup-attempts", "1", "--startup-timeout", f"{a.startup_timeout:g}",
                   "--set", f"time.horizon={a.horizon:g}"]
            t0 = time.time()
            code, s = launch(cmd, run_dir, timeout=a.startup_timeout + 120)
            first = s.get("launch_to_first_step_s")
            row = {"start": k, "exit": code, "matched": first is not None, "launch_to_first_step_s": first,
                   "wall_s": round(time.time() - t0, 1)}
            if first is None:
                row["waiting"] = waiting_lines(run_dir)
            rows.append(row)
            print(json.dumps(row), flush=True)
            log.write(json.dumps(row) + "\n")
            log.flush()
    ok = [r for r in rows if r["matched"]]
    times = [r["launch_to_first_step_s"] for r in ok]
    print(f"\n{len(ok)} of {len(rows)} secure startups matched with one attempt"
          + (f"; launch to first step median {statistics.median(times):.2f} s, max {max(times):.2f} s" if times else ""))
    return 0 if len(ok) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
