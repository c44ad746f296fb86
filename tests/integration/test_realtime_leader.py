"""In real time the leader publishes x0(k+1) on the plant's clock tick k, one
period ahead (leader::steps_to_publish), so that the pinned agents hold it
before state(k+1) comes (it.realtime_leader_ahead). A recorded 100 Hz run of
the paper's baseline:

  1. every step's x0 was published once, and equals kairos-sim's x0 of that
     step value for value (the leader stamps what it integrated to), also
     those of the ticks that came while the leader was stopped: the test
     stops it (SIGSTOP) for 45 ms, four periods, 1.5 s into the run, and it
     must send the steps it missed when it wakes (and say so in its log);
  2. x0(k) was written after clock(k-1) (never before its tick) and, in nearly
     every step, before clock(k): a period ahead (the DDS source timestamps of
     the recording: one host, one clock); x0(0) before state(0), as tick 0
     goes out a period before it;
  3. the plant's telemetry holds x0(0) at step 0, and at every later step the
     x0 of that step, never the newer one it already has, never none: an
     older one where the leader wrote the step's x0 after its tick (the
     stop), and otherwise (a sample that came after its step's period, as
     under load in CI: x0(119) at step 120 once) in at most 1 % of the
     steps, one of the three before.

Then twice a run whose leader starts 0.7 s after the other processes: the
plant must not begin before the leader's writer has matched the plant and
both pinned agents (follow_clock: the clock reader comes after the writers),
so the pinned agents and the plant hold x0 from step 0. (Before, the plant
began as soon as the leader's clock reader matched, and in 3 of 6 such runs
the pinned agents had no x0 at steps 0-2.)
"""
import csv
import json
import os
import signal
import sqlite3
import subprocess
import time

from kairos_it import Launch, args, assert_no_leftovers, bin_dir_replacing, fail, new_run_id, pid_named, run_sim

HORIZON = 5
a = args()
work = os.path.join(a.work, "realtime_leader")
run_id = new_run_id()
out = os.path.join(work, "run")
bus = os.path.join(out, "bus.sqlite")
if os.path.exists(bus):
    os.remove(bus)
STOP_AT, STOP_FOR = 1.5, 0.045  # s into the run; four periods and a half


def stop_the_leader_once(launch):
    """SIGSTOP of the run's leader for STOP_FOR s, STOP_AT s after the plant
    began (its log's 'all peers matched'); always continued."""
    plant_log = os.path.join(out, "logs", "kairos-plant.log")
    deadline = time.time() + 60
    while time.time() < deadline and launch.proc.poll() is None:
        if os.path.exists(plant_log) and "all peers matched" in open(plant_log).read():
            break
        time.sleep(0.05)
    else:
        fail("the recorded run's plant did not begin within 60 s")
    time.sleep(STOP_AT)
    pid = pid_named(run_id, "kairos-leader")
    if pid is None:
        fail("kairos-leader is not running 1.5 s into the recorded run")
    os.kill(pid, signal.SIGSTOP)
    try:
        time.sleep(STOP_FOR)
    finally:
        os.kill(pid, signal.SIGCONT)


with Launch(a, "paper-baseline.yaml", out, run_id,
            ["--mode", "realtime", "--record", "--set", f"time.horizon={HORIZON}"]) as launch:
    stop_the_leader_once(launch)
    code, log = launch.wait(timeout=HORIZON * 3 + 60)
assert_no_leftovers(run_id)
if code != 0:
    fail(f"kairos-launch exit {code}: {log[-1500:]}")
with open(os.path.join(out, "logs", "kairos-leader.log")) as f:
    said_late = [line.strip() for line in f if "sent late" in line]
if not said_late:
    fail("the leader stopped for 45 ms did not log that it sent x0 late")
sim = os.path.join(work, "sim")
run_sim(a, "paper-baseline.yaml", sim, ["--set", f"time.horizon={HORIZON}"])


def leader_columns(path):
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        cols = [c for c, name in enumerate(header) if name.startswith("x0_")]
        return [[float(row[c]) for c in cols] for row in r]


expected = leader_columns(os.path.join(sim, "telemetry.csv"))
steps = len(expected) - 1

db = sqlite3.connect(f"file:{bus}?mode=ro", uri=True)
written = {}
for topic, step, t in db.execute("SELECT topic, step, written_unix_ns FROM samples WHERE topic IN (?, ?)",
                                 ("kairos/leader/state", "kairos/clock")):
    written.setdefault(topic, {}).setdefault(step, []).append(t)
state0 = [t for (t,) in db.execute("SELECT written_unix_ns FROM samples WHERE topic LIKE 'kairos/plant/state/%' AND step = 0")]
db.close()
leader, clock = written.get("kairos/leader/state", {}), written.get("kairos/clock", {})

# 1. Once per step, the value of that step, from step 0: a Latest topic is
# volatile, so the start is gated on the recorder's readers (kairos-record
# --gate; before that gate, under SCHED_FIFO, the recording once began at
# step 11).
first = min(leader, default=0)
if sorted(leader) != list(range(0, steps + 1)):
    fail(f"x0 recorded for steps {min(leader, default=None)}..{max(leader, default=None)} ({len(leader)} distinct) "
         f"of 0..{steps}")
twice = [k for k, ts in leader.items() if len(ts) > 1]
if twice:
    fail(f"x0 of steps {twice[:10]} published {len(twice)} times more than once")
echo = subprocess.run([os.path.join(a.bin, "kairos-echo"), "--from", bus, "kairos/leader/state"],
                      capture_output=True, text=True, timeout=120)
if echo.returncode != 0:
    fail(f"kairos-echo --from: exit {echo.returncode}: {echo.stderr}")
values = {}
for line in echo.stdout.splitlines():
    s = json.loads(line)
    if s["topic"] == "kairos/leader/state":
        values[s["step"]] = s["x"]
for k in range(first, steps + 1):
    if values.get(k) != expected[k]:
        fail(f"x0({k}) published {values.get(k)}, kairos-sim's x0({k}) is {expected[k]}")

# 2. After its tick k-1, before the plant's next tick.
early = [k for k in range(max(first, 1), steps + 1) if leader[k][0] <= clock[k - 1][0]]
if early:
    fail(f"x0 of steps {early[:10]} written before the clock tick of the step before")
ahead = sum(1 for k in range(max(first, 1), steps + 1) if leader[k][0] < clock[k][0])
if ahead < 0.95 * steps:
    fail(f"only {ahead} of {steps} x0 samples were written before their step's clock tick (a period ahead)")
# Tick 0 goes out a period before state(0), so x0(0) is written before it.
if 0 in leader and state0 and not leader[0][0] < min(state0):
    fail(f"x0(0) was written {(leader[0][0] - min(state0)) / 1e6:.3f} ms after the plant's state(0): tick 0 did not come "
         f"a period before state(0)")


# 3. The plant applies x0(k) at step k, from step 0 (the leader's writer
# matched the plant's reader before the run began), never x0(k+1), which it
# already holds; x0 late for its step leaves an older one in a few steps.
def plant_holds_every_x0(run_dir, what, written_late=frozenset()):
    """`written_late`: the steps whose x0 the leader wrote after their tick."""
    rows = leader_columns(os.path.join(run_dir, "telemetry.csv"))
    if rows[0] != expected[0]:
        fail(f"{what}: the plant's telemetry holds x0 {rows[0]} at step 0, not x0(0) = {expected[0]}")
    late = []
    for k, row in enumerate(rows):
        if row == expected[k]:
            continue
        if k in written_late and row in expected[:k]:
            continue  # the leader was stopped: the plant held the last x0 it had
        if row not in expected[max(0, k - 3):k]:
            fail(f"{what}: the plant's telemetry holds x0 {row} at step {k}: neither x0({k}) = {expected[k]} nor one "
                 f"of the three before it")
        late.append(k)
    if len(late) > 0.01 * len(rows):
        fail(f"{what}: the plant held an older x0 than its step's in {len(late)} of {len(rows)} steps "
             f"(at most 1 %): steps {late[:10]}")
    return len(rows), late


written_late = {k for k in range(first, steps + 1) if k in clock and leader[k][0] > clock[k][0]}
_, late = plant_holds_every_x0(out, "the recorded run", written_late)
print(f"OK: x0 of steps {first}..{steps} published once each, equal to kairos-sim's, with the leader stopped for "
      f"{STOP_FOR * 1000:.0f} ms ({said_late[0]}); {ahead} of {steps} a period ahead of their clock tick, none before the "
      f"tick before; the plant's telemetry holds each step's own x0 from step 0 on ({len(late)} step(s) an older one, "
      f"late, besides the {len(written_late)} the leader wrote after their tick)")

# A leader that starts late: everything else waits for it, and the run must
# not begin before its writer reaches the plant and both pinned agents.
late_bin = bin_dir_replacing(a, os.path.join(work, "late-leader-bin"), "kairos-leader",
                             f"#!/bin/sh\nsleep 0.7\nexec {os.path.join(os.path.abspath(a.bin), 'kairos-leader')} \"$@\"\n")
for attempt in (1, 2):
    late_out = os.path.join(work, f"late-leader-{attempt}")
    late_id = new_run_id()
    with Launch(a, "paper-baseline.yaml", late_out, late_id,
                ["--mode", "realtime", "--bin-dir", late_bin, "-q", "--set", f"time.horizon={HORIZON}"]) as launch:
        code, log = launch.wait(timeout=HORIZON * 3 + 60)
    assert_no_leftovers(late_id)
    if code != 0:
        fail(f"late leader, run {attempt}: kairos-launch exit {code}: {log[-1500:]}")
    for i in (1, 4):  # the pinned agents of paper-baseline (B0 = diag(1.4, 0, 0, 1.2))
        with open(os.path.join(late_out, "logs", f"kairos-agent-{i}.log")) as f:
            unheard = [line.strip() for line in f if "no valid sample yet on" in line and "kairos/leader/state" in line]
        if unheard:
            fail(f"late leader, run {attempt}: kairos-agent-{i} began without x0: {unheard[:3]}")
    n, late = plant_holds_every_x0(late_out, f"late leader, run {attempt}")
    print(f"OK: with the leader started 0.7 s late (run {attempt}), the pinned agents and the plant held x0 from "
          f"step 0 ({n} steps, {len(late)} with an older one, late)")
