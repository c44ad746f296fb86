#!/usr/bin/env python3
"""Before/after on one machine in one invocation: distributed lockstep steps/s
and kairos-sim wall time of two builds, run alternately (A B A B ...), so
that the machine's noise falls on both alike. Reports medians and the ratio
B/A. Use it when a change touches the step path (e.g. a refactor).

    compare_builds.py --a OLD/bin --b NEW/bin [--rounds 5] [--scenario FILE]
                      [--horizon 20] [--domain 61] [--out DIR]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def run(cmd, timeout):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}:\n{r.stdout[-1500:]}\n{r.stderr[-1500:]}")


def lockstep(bin_dir, a, out, run_id):
    run([os.path.join(bin_dir, "kairos-launch"), "--scenario", a.scenario, "--out", out, "--run-id", str(run_id),
         "--domain", str(a.domain), "--no-plots", "-q", "--set", f"time.horizon={a.horizon}"], timeout=600)
    s = json.load(open(os.path.join(out, "summary.json")))
    return s["steps_per_second"]


def sim(bin_dir, a, out):
    t0 = time.monotonic()
    run([os.path.join(bin_dir, "kairos-sim"), "--scenario", a.scenario, "--out", out, "--no-plots", "-q"], timeout=600)
    return time.monotonic() - t0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--a", required=True, help="bin directory of the first build (before)")
    p.add_argument("--b", required=True, help="bin directory of the second build (after)")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--scenario", default=os.path.join(HERE, "..", "deploy", "scenarios", "paper-baseline.yaml"))
    p.add_argument("--horizon", type=float, default=20.0, help="s of run time of each distributed run")
    p.add_argument("--domain", type=int, default=61)
    p.add_argument("--out", default="/tmp/kairos-compare")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    res = {"a": {"steps_per_second": [], "sim_s": []}, "b": {"steps_per_second": [], "sim_s": []}}
    for r in range(a.rounds):
        for key, bin_dir in (("a", a.a), ("b", a.b)) if r % 2 == 0 else (("b", a.b), ("a", a.a)):
            res[key]["steps_per_second"].append(lockstep(bin_dir, a, os.path.join(a.out, f"{key}-{r}"), 7000 + 2 * r + (key == "b")))
            res[key]["sim_s"].append(sim(bin_dir, a, os.path.join(a.out, f"{key}-sim-{r}")))
            print(f"round {r + 1}/{a.rounds} {key}: {res[key]['steps_per_second'][-1]:.0f} steps/s, "
                  f"kairos-sim {res[key]['sim_s'][-1]:.3f} s", file=sys.stderr)
    med = {k: {m: statistics.median(v) for m, v in d.items()} for k, d in res.items()}
    paired = [b / a for a, b in zip(res["a"]["steps_per_second"], res["b"]["steps_per_second"])]
    report = {
        "scenario": os.path.basename(a.scenario), "rounds": a.rounds, "horizon_s": a.horizon, "runs": res, "median": med,
        "ratio_b_over_a": {"lockstep_steps_per_second": med["b"]["steps_per_second"] / med["a"]["steps_per_second"],
                           "lockstep_paired_median": statistics.median(paired),
                           "lockstep_paired_range": [min(paired), max(paired)],
                           "sim_wall_time": med["b"]["sim_s"] / med["a"]["sim_s"]},
    }
    json.dump(report, open(os.path.join(a.out, "compare.json"), "w"), indent=2)
    print(json.dumps(report["median"], indent=2))
    print(json.dumps(report["ratio_b_over_a"], indent=2))


if __name__ == "__main__":
    main()
