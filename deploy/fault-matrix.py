#!/usr/bin/env python3
"""The fault experiment matrix: one distributed lockstep run (kairos-launch,
one process per agent over Fast DDS) per fault class on the paper scenario,
and a table of what each did.

    python3 deploy/fault-matrix.py [--out runs/fault-matrix] [--bin build/bin] [--only 17,18] [--secure]

Columns: the fault and its parameters; whether T_p held; the entry time
(||chi|| <= radius from then on); max |u_c|; the samples the readers refused,
by reason; recovery (from the end of the fault window until ||chi|| stays
within the radius; 0 when the formation never left it). Written to
OUT/matrix.md and OUT/matrix.json; every run keeps its directory under OUT.
A fault that defeats the controller shows as a missed deadline, not hidden.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
BASE = "paper-baseline.yaml"
LEARNED = "paper-learned.yaml"


def ev(*events):
    return ["--set", "faults.events=[" + ", ".join(events) + "]"]


# (label, parameters shown, scenario, kairos-launch arguments, end of the fault window in s or None)
MATRIX = [
    ("none", "reference: the paper's FDI and disturbances only", BASE, [], None),
    ("drop", "status, every link, p = 0.2, 0.01-60 s", BASE, ev("{kind: drop, topic: status, start: 0.01, duration: 60, probability: 0.2}"), 60),
    ("drop", "status, every link, p = 0.5, 0.01-60 s", BASE, ev("{kind: drop, topic: status, start: 0.01, duration: 60, probability: 0.5}"), 60),
    ("drop", "cmd of every agent, p = 0.2, 0.01-60 s (zero applied)", BASE, ev("{kind: drop, topic: cmd, start: 0.01, duration: 60, probability: 0.2}"), 60),
    ("drop", "cmd, p = 0.2, hold_last fallback", BASE,
     ev("{kind: drop, topic: cmd, start: 0.01, duration: 60, probability: 0.2}") + ["--set", "bus.silent_agent=hold_last"], 60),
    ("delay", "status, 5 steps, 1-60 s", BASE, ev("{kind: delay, topic: status, start: 1, duration: 59, steps: 5}"), 60),
    ("delay", "cmd of agent 1, 10 steps, 5-10 s", BASE, ev("{kind: delay, topic: cmd, source: 1, start: 5, duration: 5, steps: 10}"), 10),
    ("duplicate", "state of every agent, 0.01-60 s", BASE, ev("{kind: duplicate, topic: state, start: 0.01, duration: 60}"), 60),
    ("reorder", "status, every pair, 1-60 s", BASE, ev("{kind: reorder, topic: status, start: 1, duration: 59}"), 60),
    ("freeze", "leader state to the pinned agents, 5-10 s", BASE, ev("{kind: freeze, topic: leader, start: 5, duration: 5}"), 10),
    ("freeze", "status of agent 2, 5-10 s", BASE, ev("{kind: freeze, topic: status, source: 2, start: 5, duration: 5}"), 10),
    ("corrupt", "status of agent 2: NaN, 5-7 s", BASE, ev("{kind: corrupt, topic: status, source: 2, start: 5, duration: 2, value: nan}"), 7),
    ("corrupt", "cmd of agent 1: out of range, 5-7 s", BASE, ev("{kind: corrupt, topic: cmd, source: 1, start: 5, duration: 2, value: out_of_range}"), 7),
    ("corrupt", "state of agent 3: wrong step, 5-7 s", BASE, ev("{kind: corrupt, topic: state, source: 3, start: 5, duration: 2, value: wrong_step}"), 7),
    ("corrupt", "leader: wrong run id, 5-7 s", BASE, ev("{kind: corrupt, topic: leader, start: 5, duration: 2, value: wrong_run}"), 7),
    ("corrupt", "status: wrong source, p = 0.3, 1-60 s", BASE, ev("{kind: corrupt, topic: status, start: 1, duration: 59, probability: 0.3, value: wrong_source}"), 60),
    ("spoof", "status of agent 2 claims x0 + (5, 0, 0, 0), 5-15 s", BASE, ev("{kind: spoof, topic: status, victim: 2, start: 5, duration: 10, bias: [5, 0, 0, 0]}"), 15),
    ("spoof", "cmd of agent 1 forged to (0, 0), 5-15 s", BASE, ev("{kind: spoof, topic: cmd, victim: 1, start: 5, duration: 10, bias: [0, 0]}"), 15),
    ("kill", "agent 2 SIGKILL at 5 s, restart after 2 s", BASE, ev("{kind: kill, process: agent, agent: 2, at: 5, restart_after: 2}"), 7),
    ("kill", "leader SIGKILL at 5 s, restart after 2 s", BASE, ev("{kind: kill, process: leader, at: 5, restart_after: 2}"), 7),
    ("kill", "attacker SIGKILL at 10 s, restart after 2 s", BASE, ev("{kind: kill, process: attacker, at: 10, restart_after: 2}"), 12),
    ("kill", "learning agent 2 SIGKILL at 4 s, restart after 1 s (paper-learned, s = 0.5)", LEARNED,
     ["--scale", "0.5"] + ev("{kind: kill, process: agent, agent: 2, at: 4, restart_after: 1}"), 5),
    ("partition", "namespace mode: agent 2's network down 5-8 s (ip link, no netem on this kernel)", BASE,
     ["--isolation", "netns", "--partition", "kairos-agent-2:5:8"], 8),
    ("attack", "constant bias (2, -2) on agent 1 from 8 s (replaces the paper's FDI)", BASE,
     ["--set", "attacks=[{target: 1, shape: constant, start: 8, value: [2, -2]}]"], None),
    ("attack", "ramp 0.05/s on agent 2 from 8 s (replaces the paper's FDI)", BASE,
     ["--set", "attacks=[{target: 2, shape: ramp, start: 8, slope: [0.05, 0.05]}]"], None),
    ("attack", "seeded random, amplitude 3, on agent 3 from 8 s (replaces)", BASE,
     ["--set", "attacks=[{target: 3, shape: random, start: 8, amplitude: [3, 3], seed: 5}]"], None),
    ("attack", "replay of agent 1's recorded commands onto agent 1, 5 s late, from 8 s (replaces)", BASE, "REPLAY", None),
]


def reasons(s):
    r = s.get("messages", {}).get("rejected_by_reason", {})
    text = ", ".join(f"{k} {v}" for k, v in sorted(r.items())) or "none"
    refused = s.get("attacker", {}).get("spoofing_writers_refused")
    if refused:
        text += "; DDS-Security refused the writer on " + ", ".join(refused)
    return text


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=os.path.join(HERE, "..", "runs", "fault-matrix"))
    p.add_argument("--bin", default=os.path.join(HERE, "..", "build", "bin"))
    p.add_argument("--domain", type=int, default=50)
    p.add_argument("--only", help="comma-separated row numbers (1-based) to run")
    p.add_argument("--table-only", action="store_true", help="do not run; rebuild the table from the run directories in --out")
    p.add_argument("--secure", action="store_true", help="every run with DDS-Security (kairos-launch --secure)")
    a = p.parse_args()
    launch = os.path.join(a.bin, "kairos-launch")
    if not a.table_only and not os.access(launch, os.X_OK):
        sys.exit(f"fault-matrix: {launch} not found; build first (bash deploy/test.sh) or pass --bin")
    os.makedirs(a.out, exist_ok=True)
    only = {int(x) for x in a.only.split(",")} if a.only else None
    rows = []
    for n, (kind, params, scenario, extra, end) in enumerate(MATRIX, 1):
        if only and n not in only:
            continue
        run = os.path.join(a.out, f"{n:02d}-{kind}")
        if a.table_only:
            if not os.path.exists(os.path.join(run, "summary.json")):
                continue
            r = subprocess.CompletedProcess([], 0, "", "")
        elif extra == "REPLAY":
            recorded = os.path.abspath(os.path.join(a.out, "01-none", "telemetry.csv"))
            if not os.path.exists(recorded):
                print(f"[{n}/{len(MATRIX)}] {kind}: needs row 1's telemetry; skipped", flush=True)
                continue
            extra = ["--set", f"attacks=[{{target: 1, shape: replay, start: 8, file: '{recorded}', follower: 1, delay: 5}}]"]
        if not a.table_only:
            cmd = [launch, "--scenario", os.path.join(HERE, "scenarios", scenario), "--out", run, "--no-plots", "-q",
                   "--domain", str(a.domain), *(["--secure"] if a.secure else []), *extra]
            print(f"[{n}/{len(MATRIX)}] {kind}: {params}", flush=True)
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        try:
            with open(os.path.join(run, "summary.json")) as f:
                s = json.load(f)
        except (OSError, ValueError):
            s = {"verdict": "no summary: " + r.stdout[-300:] + r.stderr[-300:]}
        entry = s.get("entry_time_s")
        recovery = None
        if entry is not None and end is not None:
            recovery = max(0.0, entry - end)
        row = {"n": n, "fault": kind, "parameters": params, "scenario": scenario, "exit": r.returncode,
               "deadline_met": bool(s.get("deadline_met")), "entry_time_s": entry, "max_abs_u": s.get("max_abs_u"),
               "final_error": s.get("formation_error_final"), "refused": reasons(s),
               "held_steps": s.get("messages", {}).get("held_steps"), "recovery_s": recovery,
               "silent_steps": sum(x["silent_steps"] for x in s.get("silent_agents", [])),
               "verdict": s.get("verdict", "?")}
        rows.append(row)
        print(f"    {row['verdict']}; refused: {row['refused']}", flush=True)

    def f(v, fmt):
        return "never" if v is None else fmt.format(v)

    lines = ["| # | fault | parameters | T_p met | entry [s] | max\\|u_c\\| | final ‖e‖ | refused by reason | held reader-steps | silent agent-steps | recovery [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rec = "—" if r["recovery_s"] is None and r["entry_time_s"] is not None else f(r["recovery_s"], "{:.2f}")
        lines.append(f"| {r['n']} | {r['fault']} | {r['parameters']} | {'yes' if r['deadline_met'] else '**NO**'} | "
                     f"{f(r['entry_time_s'], '{:.2f}')} | {f(r['max_abs_u'], '{:.6g}')} | {f(r['final_error'], '{:.3f}')} | "
                     f"{r['refused']} | {r['held_steps']} | {r['silent_steps']} | {rec} |")
    table = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "matrix.md"), "w") as fh:
        fh.write(table)
    with open(os.path.join(a.out, "matrix.json"), "w") as fh:
        json.dump(rows, fh, indent=2)
    print(table)
    print(f"results: {os.path.abspath(a.out)}")
    return 0 if all(r["exit"] == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
