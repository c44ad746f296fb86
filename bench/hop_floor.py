#!/usr/bin/env python3
"""What removing the status hop could buy, measured on the transport floor.
Runs kairos-floor with today's three hops per step (plant -> agents' status
-> neighbours -> cmd -> plant) and with two (--hops 2: no status; each agent
reads its neighbours' state and cmd, from which it would build their status)
alternately (3, 2, 2, 3, ...), so that the machine's noise falls on both,
and prints per case the medians, the ratio 2-hop / 3-hop and the median and
range of the per-round ratios. No control code runs on either side: this is
the protocol's own ceiling, not a Kairos run.

    hop_floor.py --bin BUILD/bin [--rounds 5] [--cases paper,ring8,ring16]
                 [--transports shm,udp] [--steps 1500] [--out DIR] [--domain 62]
"""
import argparse
import json
import os
import statistics
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from run import SCEN, floor, sh  # noqa: E402


def scenario_of(case, out):
    """paper (paper-baseline.yaml) or ringN / randomN (bench/make_scenario.py)."""
    if case == "paper":
        return os.path.join(SCEN, "paper-baseline.yaml")
    kind = case.rstrip("0123456789")
    n = case[len(kind):]
    if kind not in ("ring", "random") or not n:
        raise SystemExit(f"hop_floor.py: unknown case {case!r} (paper, ringN or randomN)")
    path = os.path.join(out, f"scenario-{case}.yaml")
    sh([sys.executable, os.path.join(HERE, "make_scenario.py"), n, kind, path, "--horizon", "100"], timeout=30)
    return path


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", required=True, help="the build's bin directory (kairos-floor, kairos-sim)")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--cases", default="paper,ring8,ring16")
    p.add_argument("--transports", default="shm,udp")
    p.add_argument("--steps", type=int, default=1500)
    p.add_argument("--domain", type=int, default=62)
    p.add_argument("--out", help="where the runs' files go (default: a temporary directory)")
    a = p.parse_args()
    if a.rounds < 1 or a.steps < 10:
        raise SystemExit("hop_floor.py: --rounds >= 1 and --steps >= 10")
    a.out = a.out or tempfile.mkdtemp(prefix="kairos-hop-floor-")
    os.makedirs(a.out, exist_ok=True)
    results = []
    for case in a.cases.split(","):
        scenario = scenario_of(case, a.out)
        for tr in a.transports.split(","):
            rate = {3: [], 2: []}
            for r in range(a.rounds):
                for hops in ((3, 2) if r % 2 == 0 else (2, 3)):
                    logs = os.path.join(a.out, "logs", f"{case}-{tr}-{hops}-{r}")
                    res = floor(a, scenario, a.steps, tr, timeout=600, logs=logs, extra=["--hops", str(hops)])
                    rate[hops].append(res["steps_per_second"])
                    print(f"{case} {tr} round {r + 1}/{a.rounds}, {hops} hops: {res['steps_per_second']:.0f} steps/s",
                          flush=True)
            paired = [two / three for two, three in zip(rate[2], rate[3])]
            results.append({"case": case, "transport": tr, "steps": a.steps, "rounds": a.rounds,
                            "three_hops_steps_per_s": rate[3], "two_hops_steps_per_s": rate[2],
                            "ratio_of_medians": statistics.median(rate[2]) / statistics.median(rate[3]),
                            "paired_median": statistics.median(paired), "paired_range": [min(paired), max(paired)]})
    with open(os.path.join(a.out, "hop_floor.json"), "w") as f:
        json.dump(results, f, indent=1)
    print("\n| case | transport | 3 hops [steps/s] | 2 hops [steps/s] | 2/3 | per-round 2/3: median (range) |")
    print("|---|---|---|---|---|---|")
    for x in results:
        print(f"| {x['case']} | {x['transport']} | {statistics.median(x['three_hops_steps_per_s']):.0f} | "
              f"{statistics.median(x['two_hops_steps_per_s']):.0f} | {x['ratio_of_medians']:.2f} | "
              f"{x['paired_median']:.2f} ({x['paired_range'][0]:.2f}–{x['paired_range'][1]:.2f}) |")
    print(f"\n{os.path.join(a.out, 'hop_floor.json')}")


if __name__ == "__main__":
    main()
