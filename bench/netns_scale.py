#!/usr/bin/env python3
"""Lockstep at scale, loopback versus network namespaces: random connected
directed graphs of N followers (bench/make_scenario.py, N + 3 processes),
each size run --repeat times in each mode, interleaved (loopback,
namespaces with multicast discovery, namespaces through the Discovery
Server). Reports per size and mode: runs completed, launch to first step
and steps/s (median and range over the completed runs), and for each failed
run the launcher's verdict; one JSON line per run as it finishes, the table
at the end (also in OUT/netns-scale.md, the runs in OUT/runs.jsonl). Needs
root for the namespace modes.

    python3 bench/netns_scale.py --sizes 32,64 --repeat 10 [--modes loopback,netns] [--steps 300]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

from launchlib import launch

HERE = os.path.dirname(os.path.abspath(__file__))
MODES = {"loopback": [], "netns": ["--isolation", "netns"],
         "server": ["--isolation", "netns", "--discovery", "server"], "loopback-server": ["--discovery", "server"]}
LABEL = {"loopback": "loopback, multicast", "netns": "namespaces, multicast", "server": "namespaces, Discovery Server",
         "loopback-server": "loopback, Discovery Server"}


def one_run(a, scen, n, mode, k):
    out = os.path.join(a.out, f"run-{n}-{mode}-{k}")
    cmd = [os.path.join(a.bin, "kairos-launch"), "--scenario", scen, "--out", out, "--no-plots", "-q",
           "--domain", str(a.domain), "--set", f"time.horizon={a.steps * 0.01:g}",
           "--startup-timeout", str(a.startup_timeout), "--max-wall", str(a.startup_timeout + 60 + 3 * a.steps),
           *MODES[mode]]
    t0 = time.time()
    code, s = launch(cmd, out, timeout=a.startup_timeout + 120 + 3 * a.steps)
    s.setdefault("verdict", "no summary")
    return {"followers": n, "mode": mode, "run": k, "exit": code, "wall_s": round(time.time() - t0, 1),
            "processes": len(s.get("processes", [])), "peer_wait_s": s.get("peer_wait_s"),
            "launch_to_first_step_s": s.get("launch_to_first_step_s"), "steps_per_second": s.get("steps_per_second"),
            "verdict": s.get("verdict")}


def spread(values, fmt):
    if not values:
        return "—"
    return f"{fmt.format(statistics.median(values))} ({fmt.format(min(values))}–{fmt.format(max(values))})"


def table(rows, sizes, modes):
    lines = ["| followers | processes | mode | completed | launch to first step [s] | steps/s | failures |",
             "|---|---|---|---|---|---|---|"]
    for n in sizes:
        for mode in modes:
            rs = [r for r in rows if r["followers"] == n and r["mode"] == mode]
            if not rs:
                continue
            ok = [r for r in rs if r["exit"] == 0]
            bad = sorted({str(r["verdict"] if r["exit"] != "timeout" else "no end within the time limit") for r in rs
                          if r["exit"] != 0})
            procs = n + 3 + (1 if "server" in mode else 0)
            lines.append(f"| {n} | {procs} | {LABEL[mode]} | {len(ok)} of {len(rs)} | "
                         f"{spread([r['launch_to_first_step_s'] for r in ok], '{:.1f}')} | "
                         f"{spread([r['steps_per_second'] for r in ok], '{:.0f}')} | {'; '.join(bad) or '—'} |")
    return "\n".join(lines) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(HERE, "..", "build", "bin"))
    p.add_argument("--out", default=os.path.join(HERE, "..", "runs", "netns-scale"))
    p.add_argument("--steps", type=int, default=300, help="lockstep steps per run (dt = 0.01 s)")
    p.add_argument("--sizes", default="4,8,16,32", help="follower counts, comma-separated")
    p.add_argument("--modes", default="loopback,netns,server", help="of " + ", ".join(MODES))
    p.add_argument("--repeat", type=int, default=1, help="runs per size and mode, interleaved")
    p.add_argument("--startup-timeout", type=int, default=60)
    p.add_argument("--domain", type=int, default=61)
    a = p.parse_args()
    sizes = [int(x) for x in a.sizes.split(",")]
    modes = a.modes.split(",")
    for m in modes:
        if m not in MODES:
            p.error(f"unknown mode '{m}' (known: {', '.join(MODES)})")
    if a.repeat < 1 or a.steps < 1:
        p.error("--repeat and --steps must be at least 1")
    if any(m != "loopback" for m in modes) and os.geteuid() != 0:
        p.error("the namespace and Discovery Server modes need root (namespaces); use --modes loopback")
    os.makedirs(a.out, exist_ok=True)
    rows = []
    with open(os.path.join(a.out, "runs.jsonl"), "a") as log:
        for n in sizes:
            scen = os.path.join(a.out, f"random{n}.yaml")
            subprocess.run([sys.executable, os.path.join(HERE, "make_scenario.py"), str(n), "random", scen,
                            "--horizon", "100"], check=True, timeout=60, stdout=subprocess.DEVNULL)
            for k in range(a.repeat):
                for mode in modes:
                    rows.append(one_run(a, scen, n, mode, k))
                    print(json.dumps(rows[-1]), flush=True)
                    log.write(json.dumps(rows[-1]) + "\n")
                    log.flush()
    t = table(rows, sizes, modes)
    with open(os.path.join(a.out, "netns-scale.md"), "w") as f:
        f.write(t)
    print(t)
    return 0 if all(r["exit"] == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
