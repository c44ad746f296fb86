#!/usr/bin/env python3
"""Where a distributed step's time goes, hop by hop, from a recording of the
bus. Runs `kairos-launch --record` (or reads a bus.sqlite) and, for every
step k, takes the time each sample was written:

  state -> status    status_i(k) - state_i(k): the state's delivery to agent
                     i, its wake-up, its status computed and written
  status -> cmd      cmd_i(k) - the last input of agent i for step k (its
                     neighbours' status, the leader's state if pinned): the
                     last input's delivery, the wake-up, the control step
  cmd -> state       state(k+1) - the last cmd(k): the commands' delivery to
                     the plant, its wake-up, the integration, the next
                     states written
  step               state(k+1) - state(k), split into the critical path:
                     first state -> last status -> last cmd -> next state

The times are the samples' DDS source timestamps (`written_unix_ns`: the
writer's clock when it wrote; all processes of a launched run share the
host's clock), not the recorder's receive times, which are as coarse as
its wake-ups. So each difference is the hop itself: one delivery plus the
receiving process's work, up to its write. The recorder is one more
reliable reader of every topic, so a recorded run is slower than an
unrecorded one (the steps/s printed first; compare summary.json of a run
without --record).

    hop_budget.py --bin BUILD/bin [--scenario FILE] [--horizon 20] [--transport udp]
                  [--mode lockstep|realtime] [--out DIR] [--recording FILE]
"""
import argparse
import json
import os
import sqlite3
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "integration"))
from yaml_free_graph import graph_of  # noqa: E402


def percentile(values, q):
    v = sorted(values)
    return v[min(len(v) - 1, int(q * len(v)))] if v else float("nan")


def load(recording):
    db = sqlite3.connect(f"file:{recording}?mode=ro", uri=True)
    times = {}
    columns = [r[1] for r in db.execute("PRAGMA table_info(samples)")]
    if "written_unix_ns" not in columns:
        sys.exit(f"hop_budget.py: {recording} has no written_unix_ns (recorded by an older kairos-record)")
    for topic, t, step in db.execute("SELECT topic, written_unix_ns, step FROM samples"):
        times.setdefault(topic, {}).setdefault(step, t)  # the first arrival (a repeat is a recovery)
    return times


def hops(times, adjacency, pinning, skip=20):
    n = len(adjacency)
    state = [times.get(f"kairos/plant/state/{i + 1}", {}) for i in range(n)]
    status = [times.get(f"kairos/agent/{i + 1}/status", {}) for i in range(n)]
    cmd = [times.get(f"kairos/agent/{i + 1}/cmd", {}) for i in range(n)]
    leader = times.get("kairos/leader/state", {})
    steps = sorted(set.intersection(*[set(s) for s in state]))
    out = {"state -> status": [], "status -> cmd": [], "cmd -> state": [],
           "step: first state -> last status": [], "step: last status -> last cmd": [], "step: last cmd -> next state": [],
           "step": []}
    for k in steps[skip:]:
        if k + 1 not in state[0]:
            continue
        s_k = min(state[i][k] for i in range(n))
        s_next = min(state[i][k + 1] for i in range(n))
        last_cmd = None
        ok = True
        for i in range(n):
            if k not in status[i] or k not in cmd[i]:
                ok = False
                break
            out["state -> status"].append(status[i][k] - state[i][k])
            inputs = [status[j][k] for j in range(n) if adjacency[i][j] > 0 and k in status[j]]
            if pinning[i] > 0 and k in leader:
                inputs.append(leader[k])
            if inputs:
                out["status -> cmd"].append(cmd[i][k] - max(inputs))
            last_cmd = cmd[i][k] if last_cmd is None else max(last_cmd, cmd[i][k])
        if ok:
            last_status = max(status[i][k] for i in range(n))
            out["cmd -> state"].append(s_next - last_cmd)
            # The critical path: three parts that add up to the step exactly.
            out["step: first state -> last status"].append(last_status - s_k)
            out["step: last status -> last cmd"].append(last_cmd - last_status)
            out["step: last cmd -> next state"].append(s_next - last_cmd)
            out["step"].append(s_next - s_k)
    return out


def table(out):
    lines = ["| hop | samples | median [us] | p90 [us] | p99 [us] | share of the median step |", "|---|---|---|---|---|---|"]
    step = statistics.median(out["step"]) if out["step"] else float("nan")
    for name, v in out.items():
        if not v:
            continue
        med = statistics.median(v)
        lines.append(f"| {name} | {len(v)} | {med / 1e3:.0f} | {percentile(v, 0.9) / 1e3:.0f} | {percentile(v, 0.99) / 1e3:.0f} | "
                     f"{med / step:.2f} |")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", help="bin directory with kairos-launch (not needed with --recording)")
    p.add_argument("--scenario", default=os.path.join(HERE, "..", "deploy", "scenarios", "paper-baseline.yaml"))
    p.add_argument("--horizon", type=float, default=20.0)
    p.add_argument("--transport", default="default")
    p.add_argument("--mode", default="lockstep", choices=["lockstep", "realtime"])
    p.add_argument("--domain", type=int, default=63)
    p.add_argument("--out", default="/tmp/kairos-hop-budget")
    p.add_argument("--recording", help="analyse this bus.sqlite instead of running")
    p.add_argument("--json", help="write the hop samples' percentiles here")
    a = p.parse_args()
    recording = a.recording
    if not recording:
        if not a.bin:
            sys.exit("hop_budget.py: --bin or --recording is needed")
        subprocess.run(["rm", "-rf", a.out], check=True)
        r = subprocess.run([os.path.join(a.bin, "kairos-launch"), "--scenario", a.scenario, "--out", a.out, "--record",
                            "--mode", a.mode, "--transport", a.transport, "--domain", str(a.domain), "--no-plots", "-q",
                            "--set", f"time.horizon={a.horizon}"], capture_output=True, text=True, timeout=600)
        if r.returncode != 0:
            sys.exit(f"hop_budget.py: kairos-launch exited {r.returncode}:\n{r.stderr[-2000:]}")
        recording = os.path.join(a.out, "bus.sqlite")
        s = json.load(open(os.path.join(a.out, "summary.json")))
        print(f"{a.mode}, {a.transport}: {s.get('steps_per_second', float('nan')):.0f} steps/s with the recorder; "
              f"recording complete: {s.get('recording', {}).get('complete')}")
    adjacency, pinning = graph_of(a.scenario)
    out = hops(load(recording), adjacency, pinning)
    if not out["step"]:
        sys.exit("hop_budget.py: no complete step in the recording")
    print(table(out))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({k: {"median": statistics.median(v), "p90": percentile(v, 0.9), "p99": percentile(v, 0.99), "n": len(v)}
                       for k, v in out.items() if v}, f, indent=2)


if __name__ == "__main__":
    main()
