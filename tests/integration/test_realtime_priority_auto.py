"""kairos-launch --realtime-priority auto, the default (it.realtime_priority_auto):

  1. as root, a real-time run takes SCHED_FIFO 50 in every process (the
     plant 51, the leader and the attacker settling at 49): the summary
     says 51, each process's log says its priority, no warning;
  2. as an unprivileged user (setpriv to nobody), the same command runs
     under normal scheduling to the end, and warns saying why (SCHED_FIFO
     refused), the summary says 0;
  3. --realtime-priority 0 as root: normal scheduling, no warning;
  4. lockstep as root: normal scheduling (auto is for real time only).
"""
import json
import os
import shutil
import subprocess
import tempfile

from kairos_it import args, assert_no_leftovers, fail, new_run_id

a = args()
if os.geteuid() != 0:
    fail("needs root (CI runs as root): part 1 checks that root takes SCHED_FIFO by default")
scenario = os.path.join(a.scenarios, "paper-baseline.yaml")


def launch(out, extra, prefix=()):
    run_id = new_run_id()
    cmd = [*prefix, os.path.join(os.path.abspath(a.bin), "kairos-launch"), "--scenario", scenario, "--out", out,
           "--run-id", str(run_id), "--domain", str(a.domain), "--no-plots", "-q", "--set", "time.horizon=0.5", *extra]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=90)
    finally:
        assert_no_leftovers(run_id)
    if r.returncode != 0:
        fail(f"{' '.join(extra) or 'lockstep'}: kairos-launch exit {r.returncode}: {r.stderr[-1500:]}{r.stdout[-500:]}")
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f), r.stdout + r.stderr


def log_of(out, name):
    with open(os.path.join(out, "logs", f"{name}.log")) as f:
        return f.read()


WARNING = "real time under normal scheduling"

# 1. Root, real time, nothing said: priority 50.
out = os.path.join(a.work, "rt-auto-root")
s, said = launch(out, ["--mode", "realtime"])
if s["realtime"]["realtime_priority"] != 51:
    fail(f"root, --mode realtime, no --realtime-priority: the run's priority is {s['realtime']['realtime_priority']}, "
         f"expected 51 (the plant one above the agents' 50)")
if WARNING in said:
    fail(f"root: warned although SCHED_FIFO was taken: {said[-500:]}")
for name in ("kairos-agent-1", "kairos-agent-4", "kairos-leader", "kairos-attacker"):
    if "SCHED_FIFO priority 50, memory locked" not in log_of(out, name):
        fail(f"root, auto: {name}'s log does not say it took SCHED_FIFO 50")
if "SCHED_FIFO priority 51, memory locked" not in log_of(out, "kairos-plant"):
    fail("root, auto: the plant's log does not say it took SCHED_FIFO 51")
print("OK: as root, a real-time run took SCHED_FIFO 50 by default (plant 51), without a warning")

# 2. Unprivileged: normal scheduling, a warning that says why, the run completes.
scratch = tempfile.mkdtemp(prefix="kairos-rt-auto-", dir=a.work)
os.chmod(scratch, 0o777)
try:
    out = os.path.join(scratch, "run")
    s, said = launch(out, ["--mode", "realtime"], prefix=["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"])
    if WARNING not in said or "SCHED_FIFO refused" not in said:
        fail(f"unprivileged: no warning saying SCHED_FIFO was refused: {said[-800:]}")
    if s["realtime"]["realtime_priority"] != 0 or not s["completed"]:
        fail(f"unprivileged: priority {s['realtime']['realtime_priority']}, completed {s['completed']}: expected a "
             f"completed run under normal scheduling")
    print(f"OK: unprivileged, the run went on under normal scheduling and said why: "
          f"{[line for line in said.splitlines() if WARNING in line][0][:160]}")
finally:
    shutil.rmtree(scratch, ignore_errors=True)

# 3. Asked for normal scheduling: no warning, priority 0.
out = os.path.join(a.work, "rt-auto-zero")
s, said = launch(out, ["--mode", "realtime", "--realtime-priority", "0"])
if s["realtime"]["realtime_priority"] != 0 or WARNING in said:
    fail(f"--realtime-priority 0: priority {s['realtime']['realtime_priority']}, warning {WARNING in said}")
if "SCHED_FIFO" in log_of(out, "kairos-agent-1"):
    fail("--realtime-priority 0: kairos-agent-1 took SCHED_FIFO")

# 4. Lockstep: auto is normal scheduling.
out = os.path.join(a.work, "rt-auto-lockstep")
s, said = launch(out, [])
if "SCHED_FIFO" in log_of(out, "kairos-agent-1") or WARNING in said:
    fail("lockstep, auto: kairos-agent-1 took SCHED_FIFO, or a warning was printed")
print("OK: --realtime-priority 0 and lockstep run under normal scheduling, without a warning")
