"""In real time the leader publishes x0(k+1) on the plant's clock tick k, one
period ahead (leader::steps_to_publish), so that the pinned agents hold it
before state(k+1) comes (it.realtime_leader_ahead). A recorded 100 Hz run of
the paper's baseline:

  1. every step's x0 was published once, and equals kairos-sim's x0 of that
     step value for value (the leader stamps what it integrated to);
  2. x0(k) was written after clock(k-1) (never before its tick) and, in nearly
     every step, before clock(k): a period ahead (the DDS source timestamps of
     the recording: one host, one clock);
  3. the plant's telemetry holds, at each step from its first x0 on (at most
     10 steps in), the x0 of that step, not the newer one it already has.
"""
import csv
import json
import math
import os
import sqlite3
import subprocess

from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id, run_sim

HORIZON = 5
a = args()
work = os.path.join(a.work, "realtime_leader")
run_id = new_run_id()
out = os.path.join(work, "run")
bus = os.path.join(out, "bus.sqlite")
if os.path.exists(bus):
    os.remove(bus)
with Launch(a, "paper-baseline.yaml", out, run_id,
            ["--mode", "realtime", "--record", "--set", f"time.horizon={HORIZON}"]) as launch:
    code, log = launch.wait(timeout=HORIZON * 3 + 60)
assert_no_leftovers(run_id)
if code != 0:
    fail(f"kairos-launch exit {code}: {log[-1500:]}")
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
db.close()
leader, clock = written.get("kairos/leader/state", {}), written.get("kairos/clock", {})

# 1. Once per step, the value of that step. (A Latest topic is volatile: a
# sample written before the recorder matched its writer is not delivered to
# it, so the recording may begin a few steps in; the plant's telemetry, 3.,
# covers those.)
first = min(leader, default=0)
if sorted(leader) != list(range(first, steps + 1)) or first > 10:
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

# 3. The plant applies x0(k) at step k. Its first rows may hold no x0 (NaN):
# under load the leader's writer can match the plant's reader after the
# first samples went out, which a volatile topic does not deliver again (as
# with x0(0) before the leader went ahead).
rows = leader_columns(os.path.join(out, "telemetry.csv"))
start = next((k for k, row in enumerate(rows) if not any(math.isnan(v) for v in row)), len(rows))
if start > 10:
    fail(f"the plant's telemetry holds no x0 for its first {start} steps")
for k in range(start, len(rows)):
    if rows[k] != expected[k]:
        fail(f"the plant's telemetry holds x0 {rows[k]} at step {k}, not x0({k}) = {expected[k]}")
print(f"OK: x0 of steps {first}..{steps} published once each, equal to kairos-sim's; {ahead} of {steps} a period "
      f"ahead of their clock tick, none before the tick before; the plant's telemetry holds each step's own x0 from step {start} on")
