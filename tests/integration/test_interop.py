"""A second DDS implementation on the bus (it.interop). kairos-cyclone-peer, a
C program against Cyclone DDS with its own types from idl/kairos.idl, replaces
kairos-leader in a lockstep run of the paper's baseline, started by hand:

  (b) it follows the plant's clock and publishes x0(k) on kairos/leader/state,
      and the run must equal kairos-sim's value for value (the plant records
      the leader state it received, so the x0 columns are Cyclone's samples);
  (a) it records every sample of kairos/plant/state/<i>, kairos/agent/<i>/cmd
      and kairos/clock, and every one must equal the run's telemetry.csv, with
      none missing.

Then a recorder-only peer joins a run of kairos-launch (with kairos-leader)
before it starts, and everything it recorded, leader states included, must
equal that run's telemetry, every stream whole from its first recorded step
on (the run does not wait for it: a writer it matches late gives it only its
last 256 samples before the match)."""
import csv
import json
import math
import os
import subprocess
import time

import yaml

from kairos_it import Launch, args, assert_no_leftovers, compare_telemetry, fail, kairos_commands, new_run_id, run_by_hand, run_sim

HORIZON = 15


def numbers(values):
    return ",".join(repr(float(v)) for v in values)


def leader_options(scenario):
    ld = scenario["leader"]
    if ld.get("model") != "forced_oscillator":
        fail(f"the Cyclone leader implements forced_oscillator only, not {ld.get('model')}")
    return ["--leader-x0", numbers(ld["x0"]), *[x for key in ("stiffness", "damping", "amplitude", "frequency", "phase")
                                                for x in (f"--leader-{key}", numbers(ld[key]))],
            "--dt", repr(float(scenario["time"]["dt"]))]


def read_telemetry(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    return [dict(zip(header, (float(v) for v in r))) for r in rows[1:]]


def same(a, b):
    return (math.isnan(a) and math.isnan(b)) or a == b


def check_recording(path, telemetry, followers, with_leader, late_join=False):
    """Every recorded sample equals its telemetry row; every row has its samples.
    late_join: the recorder was not awaited by the run, so a writer it matched
    after step 0 (under load, its discovery of an agent's cmd writer can lag
    the plant's) gives only its last 256 samples before the match (TRANSIENT_LOCAL,
    docs/interop.md): then each stream must be whole from its first recorded
    step to the end, with no gap, and every stream must have been recorded.
    Returns (samples seen, the latest first step of a stream)."""
    seen = set()
    with open(path) as f:
        for line_no, line in enumerate(f, 1):
            s = json.loads(line)
            k, topic, i = s["step"], s["topic"], s["follower"]
            if topic == "clock":
                if s["action"] == "step":
                    seen.add(("clock", 0, k))
                if s["steps"] != len(telemetry) - 1:
                    fail(f"{path}:{line_no}: clock says {s['steps']} steps, telemetry has {len(telemetry) - 1}")
                continue
            if not 0 <= k < len(telemetry):
                fail(f"{path}:{line_no}: step {k} outside the telemetry")
            row = telemetry[k]
            if not same(s["t"], row["t"]):
                fail(f"{path}:{line_no}: t = {s['t']}, telemetry {row['t']}")
            fields = {"state": [(f"x{i}_", s.get("x"))],
                      "leader": [("x0_", s.get("x"))],
                      "cmd": [(f"uc{i}_", s.get("u")), (f"chi{i}_", s.get("chi")), (f"W{i}_", s.get("weights"))]}[topic]
            for prefix, values in fields:
                expected = [row[f"{prefix}{j}"] for j in range(len(values))]
                if f"{prefix}{len(values)}" in row or not all(same(u, v) for u, v in zip(values, expected)):
                    fail(f"{path}:{line_no}: {topic} {i} step {k}: {prefix}* = {values}, telemetry {expected}")
            if topic == "cmd" and not (same(s["residual"], row[f"residual{i}"]) and same(s["sigma_min"], row[f"sigma{i}"])):
                fail(f"{path}:{line_no}: cmd {i} step {k}: residual/sigma differ from the telemetry")
            seen.add((topic, i, k))
    wanted = [("state", i, k) for i in range(1, followers + 1) for k in range(len(telemetry))]
    wanted += [("cmd", i, k) for i in range(1, followers + 1) for k in range(len(telemetry) - 1)]
    wanted += [("clock", 0, k) for k in range(len(telemetry) - 1)]
    if with_leader:
        wanted += [("leader", 0, k) for k in range(len(telemetry) - 1)]
    first = {}
    for topic, i, k in seen:
        first[(topic, i)] = min(k, first.get((topic, i), k))
    latest_first = 0
    if late_join:
        never = sorted({(topic, i) for topic, i, _ in wanted} - set(first))
        if never:
            fail(f"{path}: streams never recorded: {never}")
        latest_first = max(first.values())
        wanted = [(topic, i, k) for topic, i, k in wanted if k >= first[(topic, i)]]
    missing = [w for w in wanted if w not in seen]
    if missing:
        fail(f"{path}: {len(missing)} of {len(wanted)} samples never recorded, e.g. {missing[:5]}")
    return len(seen), latest_first


a = args()
peer = os.path.join(a.bin, "kairos-cyclone-peer")
scenario_file = os.path.join(a.scenarios, "paper-baseline.yaml")
overrides = ["--set", f"time.horizon={HORIZON}"]
sim_dir = os.path.join(a.work, "interop-sim")
run_sim(a, "paper-baseline.yaml", sim_dir, overrides)
with open(os.path.join(sim_dir, "scenario.resolved.yaml")) as f:
    scenario = yaml.safe_load(f)
N = len(scenario["followers"])

# (b) + (a): the Cyclone peer is the leader and the recorder.
run_id = new_run_id()
run_dir = os.path.join(a.work, "interop")
os.makedirs(run_dir, exist_ok=True)
recording = os.path.join(run_dir, "cyclone.jsonl")
common = ["--scenario", scenario_file, *overrides, "--run-dir", run_dir, "--run-id", str(run_id),
          "--domain", str(a.domain), "--step-timeout", "10"]
kairos = [("kairos-plant", [])] + ([("kairos-attacker", [])] if scenario.get("attacks") else [])
kairos += [("kairos-agent", ["--id", str(i)]) for i in range(1, N + 1)]
peer_command = [peer, "--domain", str(a.domain), "--run-id", str(run_id), "--followers", str(N), "--record", recording,
                *leader_options(scenario)]
codes = run_by_hand([(os.path.join(run_dir, "kairos-cyclone-peer.log"), peer_command)] + kairos_commands(a, run_dir, common, kairos),
                    120)
assert_no_leftovers(run_id)
if any(codes):
    with open(os.path.join(run_dir, "kairos-cyclone-peer.log")) as f:
        fail(f"exit codes {codes} (kairos-cyclone-peer first); its log: {f.read()}")
diff = compare_telemetry(os.path.join(sim_dir, "telemetry.csv"), os.path.join(run_dir, "telemetry.csv"))
if diff:
    fail("the run led by the Cyclone leader differs from kairos-sim: " + diff)
telemetry = read_telemetry(os.path.join(run_dir, "telemetry.csv"))
led, _ = check_recording(recording, telemetry, N, with_leader=False)

# (a) again, beside kairos-leader: a recorder that only listens.
run_id = new_run_id()
out = os.path.join(a.work, "interop-launch")
recording = os.path.join(a.work, "interop-launch.jsonl")
with open(os.path.join(a.work, "interop-listener.log"), "w") as log:
    listener = subprocess.Popen([peer, "--domain", str(a.domain), "--run-id", str(run_id), "--followers", str(N),
                                 "--record", recording], stdout=log, stderr=log)
    try:
        with Launch(a, "paper-baseline.yaml", out, run_id, overrides) as launch:
            code, launch_log = launch.wait(timeout=120)
            # Inside the block: leaving it kills whatever still has the run id on its command line.
            # The run's processes leave without a participant dispose (docs/runtime.md), so the
            # listener may see their writers go only when their 3 s lease expires.
            t_end = time.time()
            listened = listener.wait(timeout=30)
            listener_lag = time.time() - t_end
    finally:
        if listener.poll() is None:
            listener.kill()
            listener.wait()
assert_no_leftovers(run_id)
if code != 0 or listened != 0:
    fail(f"kairos-launch exit {code}, listener exit {listened}: {launch_log[-2000:]}")
heard, late = check_recording(recording, read_telemetry(os.path.join(out, "telemetry.csv")), N, with_leader=True,
                              late_join=True)
print(f"OK: the Cyclone leader's run equals kairos-sim ({len(telemetry)} rows); its {led} recorded samples, none "
      f"missing, and a listener's {heard} beside kairos-leader (every stream whole from step {late} on at the latest) "
      f"equal the telemetry; the listener ended {listener_lag:.1f} s after the run")
