#!/usr/bin/python3
"""A soak: one long real-time run at 100 Hz of the paper scenario with
seeded random faults, and a check that nothing went unaccounted for.

Faults, all drawn from --seed:
  - bus faults in the scenario (faults.events): windows of drop, delay,
    duplicate, reorder and corrupt (nan, inf, out_of_range, wrong_step,
    wrong_source, wrong_run) on random topics, one every ~--every s;
  - scheduled kills (kind: kill) of every agent and the leader, once each
    (the scenario allows one per process), restarted 2 s later;
  - kill -9 of a random agent by hand every ~--hand-kill-every s, which
    kairos-launch --restart-crashed restarts with --resume.

Checks afterwards (each a line of the table, docs/faults.md):
  - the run completed, the plant exited 0, nothing hung (the launcher's wall
    limit is the horizon + 120 s);
  - no non-finite value used (summary nonfinite_values == 0);
  - every scheduled kill is in process_faults with its restart, every hand
    kill is a "crashed" event restarted; every corrupt kind injected shows up
    under its rejection reason, drops as held steps;
  - RSS of every process, sampled every 10 s from /proc: the mean over the
    last 10 % of the run against the mean over 10-20 % (after warm-up).

    /usr/bin/python3 deploy/soak.py [--horizon 3600] [--seed 1] [--out runs/soak] [--bin build/bin] [--priority 50]
"""
import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time

from run_processes import process_name, rss_kb, run_processes

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
REASON = {"nan": "not finite", "inf": "not finite", "-inf": "not finite", "out_of_range": "out of range",
          "wrong_step": "from the future", "wrong_source": "wrong source", "wrong_run": "wrong run"}


def bus_events(rng, horizon, every, followers):
    events = []
    t = 5.0
    while t < horizon - 30:
        kind = rng.choice(["drop", "delay", "duplicate", "reorder", "corrupt", "corrupt"])
        topic = rng.choice(["state", "status", "cmd", "leader"])
        e = {"kind": kind, "topic": topic, "start": round(t, 2), "duration": round(rng.uniform(3, 15), 2)}
        if topic != "leader" and rng.random() < 0.5:
            e["source"] = rng.randint(1, followers)
        if kind in ("drop", "duplicate", "corrupt"):
            e["probability"] = round(rng.uniform(0.1, 0.6), 2)
        if kind == "delay":
            e["steps"] = rng.randint(1, 8)
        if kind == "corrupt":
            e["value"] = rng.choice(list(REASON))
        events.append(e)
        t += rng.uniform(0.5, 1.5) * every
    return events


def kill_events(rng, horizon, followers):
    procs = [("agent", i) for i in range(1, followers + 1)] + [("leader", None)]
    out = []
    for p, i in procs:
        e = {"kind": "kill", "process": p, "at": round(rng.uniform(60, horizon - 60), 2), "restart_after": 2}
        if i:
            e["agent"] = i
        out.append(e)
    return out


def pids_of(run_id):
    """{name: pid} of the run's processes but the launcher."""
    names = {process_name(argv): pid for pid, argv in run_processes(run_id).items()}
    names.pop("kairos-launch", None)
    return names


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default=os.path.join(ROOT, "deploy", "scenarios", "paper-learned.yaml"))
    p.add_argument("--horizon", type=float, default=3600)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--every", type=float, default=60, help="mean seconds between bus-fault windows")
    p.add_argument("--hand-kill-every", type=float, default=300, help="mean seconds between kill -9 of an agent by hand")
    p.add_argument("--priority", type=int, default=50, help="--realtime-priority (0: normal scheduling)")
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "soak"))
    p.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    p.add_argument("--domain", type=int, default=70)
    a = p.parse_args()
    rng = random.Random(a.seed)
    followers = 4
    bus = bus_events(rng, a.horizon, a.every, followers)
    kills = kill_events(rng, a.horizon, followers)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "faults.json"), "w") as f:
        json.dump({"bus": bus, "kills": kills}, f, indent=1)
    run_id = rng.randrange(1, 2**62)
    run_dir = os.path.join(a.out, "run")
    cmd = [os.path.join(a.bin, "kairos-launch"), "--scenario", a.scenario, "--out", run_dir, "--mode", "realtime",
           "--domain", str(a.domain), "--run-id", str(run_id), "--no-plots", "--restart-crashed", "--max-restarts", "1000",
           "--max-wall", str(a.horizon + 120), "--set", f"time.horizon={a.horizon:g}", "--set", f"faults.seed={a.seed}",
           "--set", "faults.events=" + json.dumps(bus + kills)]
    if a.priority:
        cmd += ["--realtime-priority", str(a.priority)]
    log = open(os.path.join(a.out, "launch.log"), "w")
    started = time.time()
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    rss = {}  # name -> [(t, kB)]
    hand_kills = []
    next_kill = started + 30 + rng.uniform(0.5, 1.5) * a.hand_kill_every
    next_sample = started + 5
    try:
        while proc.poll() is None:
            now = time.time()
            if now >= next_sample:
                for name, pid in pids_of(run_id).items():
                    kb = rss_kb(pid)
                    if kb:
                        rss.setdefault(name, []).append((now - started, kb))
                next_sample += 10
            if now >= next_kill and now - started < a.horizon - 60:
                i = rng.randint(1, followers)
                pid = pids_of(run_id).get(f"kairos-agent-{i}")
                if pid:
                    os.kill(pid, signal.SIGKILL)
                    hand_kills.append({"agent": i, "t_s": round(now - started, 1)})
                    print(f"soak: kill -9 kairos-agent {i} at {now - started:.0f} s", flush=True)
                next_kill = now + rng.uniform(0.5, 1.5) * a.hand_kill_every
            time.sleep(0.5)
    except KeyboardInterrupt:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    code = proc.returncode
    wall = time.time() - started
    with open(os.path.join(run_dir, "summary.json")) as f:
        s = json.load(f)
    report = account(s, bus, kills, hand_kills, rss, a.horizon, code, wall)
    with open(os.path.join(a.out, "soak.json"), "w") as f:
        json.dump({"report": report, "hand_kills": hand_kills, "rss": rss}, f, indent=1)
    print(table(report))
    return 0 if all(r["ok"] for r in report) else 1


def account(s, bus, kills, hand_kills, rss, horizon, code, wall):
    rows = []

    def row(what, value, ok):
        rows.append({"check": what, "value": value, "ok": bool(ok)})

    row("run completed, plant exit 0, no hang", f"launcher exit {code}, wall {wall:.0f} s for {horizon:g} s, "
        f"completed {s.get('completed')}", code == 0 and s.get("completed", True) is not False)
    row("no non-finite value used", f"nonfinite_values = {s.get('nonfinite_values')}", s.get("nonfinite_values") == 0)
    events = s.get("process_faults", [])
    for k in kills:
        name = "kairos-leader" if k["process"] == "leader" else f"kairos-agent-{k['agent']}"
        e = next((e for e in events if e.get("process") == name and "killed_at_step" in e), None)
        row(f"scheduled kill of {name} at {k['at']} s", e and f"killed at step {e.get('killed_at_step')}, restarted at step "
            f"{e.get('restarted_at_step')}", e is not None and e.get("restarted_at_step") is not None)
    crashed = [e for e in events if e.get("event") == "crashed"]
    restarted = [e for e in crashed if e.get("restarted_at_step") is not None]
    row("kill -9 by hand, restarted", f"{len(hand_kills)} kills, {len(crashed)} crashes seen, {len(restarted)} restarted",
        len(crashed) == len(hand_kills) == len(restarted))
    reasons = s.get("messages", {}).get("rejected_by_reason", {})
    for value in sorted({e["value"] for e in bus if e["kind"] == "corrupt"}):
        n = sum(1 for e in bus if e["kind"] == "corrupt" and e["value"] == value)
        row(f"corrupt {value} ({n} windows)", f"'{REASON[value]}': {reasons.get(REASON[value], 0)}",
            reasons.get(REASON[value], 0) > 0)
    for kind, reason in (("duplicate", "duplicate"), ("reorder", "superseded")):
        n = sum(1 for e in bus if e["kind"] == kind)
        if n:
            row(f"{kind} ({n} windows)", f"'{reason}': {reasons.get(reason, 0)}", reasons.get(reason, 0) > 0)
    drops = sum(1 for e in bus if e["kind"] == "drop")
    if drops:
        row(f"drop ({drops} windows)", f"held_steps = {s.get('messages', {}).get('held_steps')}",
            (s.get("messages", {}).get("held_steps") or 0) > 0)
    for name, samples in sorted(rss.items()):
        early = [kb for t, kb in samples if 0.1 * horizon <= t < 0.2 * horizon]
        late = [kb for t, kb in samples if t >= 0.9 * horizon]
        if early and late:
            e, l = sum(early) / len(early), sum(late) / len(late)
            row(f"RSS {name}", f"{e / 1024:.1f} → {l / 1024:.1f} MB ({(l / e - 1) * 100:+.1f} %)", l <= e * 1.10)
    row("deadline (not a soak check)", s.get("verdict"), True)
    return rows


def table(rows):
    out = ["| check | measured | ok |", "|---|---|---|"]
    out += [f"| {r['check']} | {r['value']} | {'yes' if r['ok'] else '**no**'} |" for r in rows]
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
