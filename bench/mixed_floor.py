#!/usr/bin/env python3
"""Which side of a lockstep run costs the gap to the floor: runs the plant,
the leader and attacker, and the agents each either as Kairos's process (K)
or as kairos-floor's (F), which speak the same topics, types and stamps, and
prints per combination the median steps/s and its ratio to the all-floor run.
Combinations are named plant, leader+attacker, agents: FFF is the floor,
KKK Kairos, FFK Kairos's agents alone on the floor, KFF Kairos's plant alone.
Rounds alternate the combinations' order, so that the machine's noise falls
on all of them. A floor process neither checks nor learns anything, so a mix
measures the transport and step pattern plus the Kairos side's own cost.

    mixed_floor.py --bin BUILD/bin [--case ring8] [--rounds 4] [--steps 750]
                   [--transport shm] [--mixes FFF,KKK,FFK,KFF,FKF] [--out DIR]
"""
import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from hop_floor import scenario_of  # noqa: E402
from run import kill_run, plant_result, process_set  # noqa: E402


def run_mix(a, mix, scenario, n, has_attacker, logs):
    """One run of MIX (e.g. "KKF"); returns the plant's steps/s."""
    run_id = random.randrange(1, 2**62)
    os.makedirs(logs, exist_ok=True)
    common = ["--scenario", scenario, "--run-id", str(run_id), "--domain", str(a.domain), "--transport", a.transport,
              "--run-dir", logs]

    def argv(kind, role, extra=()):
        if kind == "K":  # Kairos: the horizon gives the steps. A short step timeout: beside floor processes,
            # the end-of-run reports (plant) and acknowledgements (agents) never come; the steps are long over then.
            return [os.path.join(a.bin, "kairos-" + role), *common, "--set", f"time.horizon={a.steps * 0.01:g}",
                    "--step-timeout", "3", *extra]
        return [os.path.join(a.bin, "kairos-floor"), "--role", role, "--steps", str(a.steps), *common, *extra]
    roles = [(mix[0], "plant", ())] + [(mix[1], "leader", ())] + ([(mix[1], "attacker", ())] if has_attacker else []) + \
        [(mix[2], "agent", ("--id", str(i))) for i in range(1, n + 1)]
    procs, files = [], []
    try:
        for kind, role, extra in roles:
            name = role + ("-" + extra[1] if extra else "")
            files.append(open(os.path.join(logs, name + ".log"), "w"))
            out = subprocess.PIPE if role == "plant" else files[-1]
            procs.append(subprocess.Popen(argv(kind, role, extra), stdout=out, stderr=files[-1], text=True))
        stdout, _ = procs[0].communicate(timeout=a.timeout)
        if procs[0].returncode != 0:
            raise RuntimeError(f"{mix}: the plant exited {procs[0].returncode} (logs in {logs})")
        if mix[0] == "K":
            with open(os.path.join(logs, "summary.json")) as f:
                return json.load(f)["steps_per_second"]
        return plant_result(stdout, logs)["steps_per_second"]
    except subprocess.TimeoutExpired as e:
        raise RuntimeError(f"{mix}: no result within {a.timeout} s (logs in {logs})") from e
    finally:
        for p in procs:
            if p.poll() is None:
                try:
                    p.wait(timeout=15)  # a Kairos agent still owes its report; a floor one its acknowledgements
                except subprocess.TimeoutExpired:
                    p.kill()
        kill_run(run_id)
        for f in files:
            f.close()


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", required=True, help="the build's bin directory (kairos-floor, kairos-plant, ...)")
    p.add_argument("--case", default="ring8", help="paper, ringN or randomN (bench/make_scenario.py)")
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--steps", type=int, default=750)
    p.add_argument("--transport", default="shm")
    p.add_argument("--mixes", default="FFF,KKK,FFK,KFF,FKF")
    p.add_argument("--domain", type=int, default=63)
    p.add_argument("--timeout", type=float, default=300, help="seconds a run may take")
    p.add_argument("--out", help="where the runs' files go (default: a temporary directory)")
    a = p.parse_args()
    mixes = a.mixes.split(",")
    if a.rounds < 1 or a.steps < 10 or any(len(m) != 3 or set(m) - {"K", "F"} for m in mixes):
        raise SystemExit("mixed_floor.py: --rounds >= 1, --steps >= 10, --mixes of three letters K or F each (e.g. FFK)")
    a.out = a.out or tempfile.mkdtemp(prefix="kairos-mixed-floor-")
    os.makedirs(a.out, exist_ok=True)
    scenario = scenario_of(a.case, a.out)
    n, has_attacker = process_set(a, scenario)
    rate = {m: [] for m in mixes}
    for r in range(a.rounds):
        for m in (mixes if r % 2 == 0 else mixes[::-1]):
            rate[m].append(run_mix(a, m, scenario, n, has_attacker, os.path.join(a.out, f"{m}-{r}")))
            print(f"{a.case} {a.transport} round {r + 1}/{a.rounds}, {m}: {rate[m][-1]:.0f} steps/s", flush=True)
    with open(os.path.join(a.out, "mixed_floor.json"), "w") as f:
        json.dump({"case": a.case, "transport": a.transport, "steps": a.steps, "steps_per_s": rate}, f, indent=1)
    base = statistics.median(rate["FFF"]) if "FFF" in rate else None
    print("\n| plant, leader+attacker, agents | steps/s (median) | range | / FFF |")
    print("|---|---|---|---|")
    for m in mixes:
        med = statistics.median(rate[m])
        print(f"| {m} | {med:.0f} | {min(rate[m]):.0f}–{max(rate[m]):.0f} | {med / base:.2f} |" if base else
              f"| {m} | {med:.0f} | {min(rate[m]):.0f}–{max(rate[m]):.0f} | – |")
    print(f"\n{os.path.join(a.out, 'mixed_floor.json')}")


if __name__ == "__main__":
    main()
