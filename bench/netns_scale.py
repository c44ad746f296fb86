#!/usr/bin/env python3
"""Lockstep across network namespaces versus loopback, by size: random
connected directed graphs with 4, 8, 16 and 32 followers (bench/make_scenario.py),
one kairos-launch run each way (loopback, namespaces with multicast
discovery, namespaces with the Discovery Server); discovery time (the plant's wait for every
peer) and steps per second. Needs root (namespaces).

    python3 bench/netns_scale.py [--bin build/bin] [--out runs/netns-scale] [--steps 300]
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(HERE, "..", "build", "bin"))
    p.add_argument("--out", default=os.path.join(HERE, "..", "runs", "netns-scale"))
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--sizes", default="4,8,16,32")
    p.add_argument("--domain", type=int, default=61)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for n in [int(x) for x in a.sizes.split(",")]:
        scen = os.path.join(a.out, f"random{n}.yaml")
        subprocess.run([sys.executable, os.path.join(HERE, "make_scenario.py"), str(n), "random", scen, "--horizon", "100"],
                       check=True, timeout=60)
        for mode, extra in [("loopback", []), ("netns", ["--isolation", "netns"]),
                            ("netns + discovery server", ["--isolation", "netns", "--discovery", "server"])]:
            out = os.path.join(a.out, f"run-{n}-{mode}")
            cmd = [os.path.join(a.bin, "kairos-launch"), "--scenario", scen, "--out", out, "--no-plots", "-q",
                   "--domain", str(a.domain), "--set", f"time.horizon={a.steps * 0.01:g}", "--startup-timeout", "40", *extra]
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
            try:
                with open(os.path.join(out, "summary.json")) as f:
                    s = json.load(f)
            except (OSError, ValueError):
                s = {"processes": [], "verdict": "no summary"}
            rows.append({"followers": n, "processes": len(s["processes"]), "mode": mode, "exit": r.returncode,
                         "discovery_s": s.get("peer_wait_s"), "launch_to_first_step_s": s.get("launch_to_first_step_s"),
                         "steps_per_second": s.get("steps_per_second"), "verdict": s.get("verdict")})
            print(rows[-1], flush=True)
    def f(v, fmt):
        return "—" if v is None else fmt.format(v)

    lines = ["| followers | processes | mode | plant's wait for peers [s] | launch to first step [s] | steps/s | result |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        result = "ok" if r["exit"] == 0 else "**FAILED**: " + str(r["verdict"])
        lines.append(f"| {r['followers']} | {r['processes']} | {r['mode']} | {f(r['discovery_s'], '{:.2f}')} | "
                     f"{f(r['launch_to_first_step_s'], '{:.2f}')} | {f(r['steps_per_second'], '{:.0f}')} | {result} |")
    table = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "netns-scale.md"), "w") as f:
        f.write(table)
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
