#!/usr/bin/python3
"""Lockstep in containers versus loopback and namespaces, by size: random
connected directed graphs (bench/make_scenario.py) with 8 and 16 followers,
300 steps, one run each way: kairos-launch on loopback, kairos-launch
--isolation netns, and compose through podman (deploy/containers.sh run,
multicast). Launch to first step and steps/s. Needs root and the image
(bash deploy/containers.sh build --fast).

    /usr/bin/python3 bench/containers_scale.py [--bin build/bin] [--sizes 8,16] [--out runs/containers-scale]
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def launch_row(a, scen, out, extra):
    cmd = [os.path.join(a.bin, "kairos-launch"), "--scenario", scen, "--out", out, "--no-plots", "-q", "--domain", "62",
           "--set", f"time.horizon={a.steps * 0.01:g}", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    try:
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
    except (OSError, ValueError):
        return {"exit": r.returncode, "verdict": "no summary"}
    return {"exit": r.returncode, "processes": len(s["processes"]), "launch_to_first_step_s": s.get("launch_to_first_step_s"),
            "steps_per_second": s.get("steps_per_second")}


def compose_row(a, scen, out):
    r = subprocess.run(["bash", os.path.join(ROOT, "deploy", "containers.sh"), "run", "--scenario", scen, "--out", out,
                        "--bin", a.bin, "--set", f"time.horizon={a.steps * 0.01:g}"], capture_output=True, text=True,
                       timeout=1800)
    try:
        with open(os.path.join(out, "result.json")) as f:
            res = json.load(f)
    except (OSError, ValueError):
        return {"exit": r.returncode, "verdict": "no result"}
    return {"exit": r.returncode, "processes": res.get("containers"), "launch_to_first_step_s": res.get("launch_to_first_step_s"),
            "steps_per_second": res.get("steps_per_second")}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "containers-scale"))
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--sizes", default="8,16")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for n in [int(x) for x in a.sizes.split(",")]:
        scen = os.path.join(a.out, f"random{n}.yaml")
        subprocess.run([sys.executable, os.path.join(HERE, "make_scenario.py"), str(n), "random", scen, "--horizon", "100"],
                       check=True, timeout=60)
        for mode in ("loopback", "netns", "compose (podman)"):
            out = os.path.join(a.out, f"run-{n}-{mode.split()[0]}")
            row = (compose_row(a, scen, out) if mode.startswith("compose")
                   else launch_row(a, scen, out, ["--isolation", "netns"] if mode == "netns" else []))
            rows.append({"followers": n, "mode": mode, **row})
            print(rows[-1], flush=True)

    def f(v, fmt):
        return "—" if v is None else fmt.format(v)
    print("| followers | processes | mode | launch to first step [s] | steps/s | result |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['followers']} | {f(r.get('processes'), '{}')} | {r['mode']} | {f(r.get('launch_to_first_step_s'), '{:.2f}')} "
              f"| {f(r.get('steps_per_second'), '{:.0f}')} | {'ok' if r['exit'] == 0 else 'FAILED: ' + str(r.get('verdict'))} |")
    with open(os.path.join(a.out, "scale.json"), "w") as fh:
        json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
