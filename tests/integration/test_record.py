"""kairos-record, kairos-echo --from and kairos-replay on a lockstep run of the
paper's baseline (it.record):

  1. kairos-launch --record's recording holds every sample of every topic,
     although its recorder is stopped (SIGSTOP) for 1 s mid-run, hundreds of
     steps' worth (a Stream writer waits for it instead of overwriting what
     it lacks, docs/runtime.md), and its summary says so: per topic, the distinct steps it holds are the counts the plant's
     and the agents' links accepted (summary.json), and the recorded states
     and commands equal telemetry.csv value for value;
  2. kairos-replay --rate max republishes it into another run id, a second
     recorder takes it, and both recordings hold the same samples in the same
     order per topic (the CDR bytes but for the run id);
  3. a recorder killed with SIGKILL mid-run leaves a file that opens and holds,
     per topic, every step from the first up to where it was cut, and the run
     goes on to its end once the dead recorder is unmatched (its lease).
"""
import json
import math
import os
import signal
import sqlite3
import subprocess
import time

from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id, run_processes

HORIZON = 15
a = args()
N = 4
work = os.path.join(a.work, "record")
os.makedirs(work, exist_ok=True)


def recorder(path, run_id, log):
    if os.path.exists(path):
        os.remove(path)
    return subprocess.Popen([os.path.join(a.bin, "kairos-record"), "--run-id", str(run_id), "--followers", str(N),
                             "--domain", str(a.domain), "--out", path], stdout=log, stderr=log)


def recorded_step(path):
    """The newest step committed to a recording being written, or -1."""
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=0.1)
        try:
            row = db.execute("SELECT MAX(step) FROM samples").fetchone()
        finally:
            db.close()
        return -1 if row is None or row[0] is None else row[0]
    except sqlite3.Error:
        return -1


def wait_recorded(path, step, timeout=30.0):
    """Waits until the recording at `path` holds a sample of `step` or later;
    returns the newest step then, or fails."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        held = recorded_step(path)
        if held >= step:
            return held
        time.sleep(0.01)
    fail(f"{path}: no sample of step {step} or later within {timeout} s")


def recorder_pid(run_id, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for pid in run_processes(run_id):
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    if os.path.basename(f.read().split(b"\0")[0].decode()) == "kairos-record":
                        return pid
            except OSError:
                pass
        time.sleep(0.02)
    fail(f"run {run_id}: no kairos-record process within {timeout} s")


def echo(path):
    r = subprocess.run([os.path.join(a.bin, "kairos-echo"), "--from", path], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        fail(f"kairos-echo --from {path}: exit {r.returncode}: {r.stderr}")
    return [json.loads(x) for x in r.stdout.splitlines()]


def by_topic(samples):
    out = {}
    for s in samples:
        out.setdefault(s["topic"], []).append(s)
    return out


def same(u, v):
    return (u is None and (v is None or math.isnan(v))) or u == v


# 1. kairos-launch --record: everything, checked against the run's own counters and telemetry.
# Its recorder is stopped for 1 s once it holds step 200: at lockstep's pace
# (1 000 steps/s and more) a writer that kept only its last samples would
# overwrite hundreds it had not got.
STEPS = HORIZON * 100
run_id = new_run_id()
bus = os.path.join(work, "run", "bus.sqlite")
if os.path.exists(bus):
    os.remove(bus)
with Launch(a, "paper-baseline.yaml", os.path.join(work, "run"), run_id,
            ["--set", f"time.horizon={HORIZON}", "--record"]) as launch:
    paused = recorder_pid(run_id)
    paused_at = wait_recorded(bus, 200)
    os.kill(paused, signal.SIGSTOP)
    time.sleep(1.0)
    os.kill(paused, signal.SIGCONT)
    code, out = launch.wait(timeout=120)
assert_no_leftovers(run_id)
if code != 0:
    fail(f"kairos-launch --record exit {code}: {out[-1500:]}")
if paused_at > STEPS - 300:
    fail(f"the recorder was stopped at step {paused_at} of {STEPS}: too late to hold the run back (a slow host?)")
with open(os.path.join(work, "run", "summary.json")) as f:
    summary = json.load(f)
topics = by_topic(echo(bus))
links = list(summary["plant_links"]) + [l for ag in summary["agents"] for l in ag["bus"]["links"]]
for link in links:
    steps = {s["step"] for s in topics.get(link["topic"], [])}
    if len(steps) != link["accepted"]:
        gaps = sorted(set(range(min(steps, default=0), max(steps, default=-1) + 1)) - steps)
        fail(f"{link['topic']}: {len(steps)} distinct steps recorded (steps {min(steps, default=None)}..{max(steps, default=None)}, "
             f"missing {gaps[:10]}), the run's link accepted {link['accepted']}")
# The launcher's own account of the recording, against the file read here.
account = summary.get("recording", {})
if not account.get("complete") or account.get("samples") != sum(len(s) for s in topics.values()):
    fail(f"summary.json recording {dict((k, v) for k, v in account.items() if k != 'topics')} disagrees with the file "
         f"({sum(len(s) for s in topics.values())} samples)")
expected = {f"kairos/plant/state/{i}" for i in range(1, N + 1)} | {f"kairos/agent/{i}/{x}" for i in range(1, N + 1) for x in
                                                                      ("cmd", "status", "report")}
expected |= {"kairos/clock", "kairos/leader/state"} | {f"kairos/attack/{i}" for i in range(1, N + 1)}
if set(topics) != expected:
    fail(f"topics recorded: {sorted(set(topics) ^ expected)} differ from a run's")
with open(os.path.join(work, "run", "telemetry.csv")) as f:
    header, *rows = [line.rstrip("\n").split(",") for line in f]
rows = [dict(zip(header, map(float, r))) for r in rows]
checked = 0
for i in range(1, N + 1):
    for s in topics[f"kairos/plant/state/{i}"]:
        if [rows[s["step"]][f"x{i}_{j}"] for j in range(len(s["x"]))] != s["x"]:
            fail(f"state {i} step {s['step']}: recorded {s['x']} differs from the telemetry")
        checked += 1
    for s in topics[f"kairos/agent/{i}/cmd"]:
        row = rows[s["step"]]
        for key, col in (("u", "uc"), ("chi", "chi"), ("weights", "W")):
            if not all(same(v, row[f"{col}{i}_{j}"]) for j, v in enumerate(s[key])):
                fail(f"cmd {i} step {s['step']}: recorded {key} {s[key]} differs from the telemetry")
        checked += 1

# 2. Replay into another run id; a second recorder takes it.
replay_id = new_run_id()
again = os.path.join(work, "replayed.sqlite")
with open(os.path.join(work, "replay.log"), "w") as log:
    rec2 = recorder(again, replay_id, log)
    try:
        r = subprocess.run([os.path.join(a.bin, "kairos-replay"), bus, "--run-id", str(replay_id), "--rate", "max",
                            "--wait", "20"], capture_output=True, text=True, timeout=240)
        recorded2 = rec2.wait(timeout=30)
    finally:
        if rec2.poll() is None:
            rec2.kill()
            rec2.wait()
if r.returncode != 0 or recorded2 != 0:
    fail(f"kairos-replay exit {r.returncode} ({r.stderr.strip()}), second recorder exit {recorded2}")
replayed = by_topic(echo(again))
for topic, samples in topics.items():
    strip = lambda ss: [{k: v for k, v in s.items() if k not in ("run_id", "received_unix_ns")} for s in ss]
    if strip(replayed.get(topic, [])) != strip(samples):
        fail(f"{topic}: the replay's recording ({len(replayed.get(topic, []))} samples) differs from the original ({len(samples)})")
if any(s["run_id"] != replay_id for ss in replayed.values() for s in ss):
    fail("replayed samples do not carry the new run id")

# 3. SIGKILL mid-run: what was committed is there, a prefix of every topic.
run_id = new_run_id()
cut = os.path.join(work, "killed.sqlite")
with open(os.path.join(work, "killed.log"), "w") as log:
    rec3 = recorder(cut, run_id, log)
    try:
        time.sleep(0.5)
        with Launch(a, "paper-baseline.yaml", os.path.join(work, "run-killed"), run_id,
                    ["--set", f"time.horizon={HORIZON}"]) as launch:
            wait_recorded(cut, 200)
            rec3.send_signal(signal.SIGKILL)
            rec3.wait(timeout=10)
            code, out = launch.wait(timeout=120)
    finally:
        if rec3.poll() is None:
            rec3.kill()
            rec3.wait()
assert_no_leftovers(run_id)
if code != 0:
    fail(f"the run whose recorder was killed failed: {out[-1500:]}")
db = sqlite3.connect(cut)
rows_cut = db.execute("SELECT topic, COUNT(DISTINCT step), MIN(step), MAX(step) FROM samples GROUP BY topic").fetchall()
db.close()
if not rows_cut:
    fail("the killed recording holds no sample")
for topic, distinct, lo, hi in rows_cut:
    if distinct != hi - lo + 1:
        fail(f"killed recording, {topic}: steps {lo}..{hi} with {hi - lo + 1 - distinct} missing")
held = max(r[3] for r in rows_cut)
if held >= STEPS:
    fail(f"the killed recording holds every step up to {held}: the recorder was not killed mid-run")
print(f"OK: {sum(len(s) for s in topics.values())} samples on {len(topics)} topics match the run's link counters; "
      f"{checked} states and commands equal the telemetry; the replay recorded the same; the recorder "
      f"stopped for 1 s at step {paused_at} missed nothing; one killed mid-run left a readable file up to step {held} "
      f"and the run went on to its end")
