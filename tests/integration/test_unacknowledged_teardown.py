"""A run process that ends while a peer has not acknowledged its samples
leaves at once, with its writers kept.

Fast DDS 2.9 deletes a writer by releasing its history's samples one lock at
a time, and a writer that some reader has not acknowledged keeps its
periodic heartbeat running (every 50 ms on Kairos's Stream topics): fired
between two releases, the heartbeat walks a history of released samples
and spins for good (seen in a benchmark run). So a participant whose
writers are not all acknowledged keeps them until the process ends
(~Participant). Here agent 2 is stopped (SIGSTOP: alive, matched, silent)
in a lockstep run with a 1 s step timeout, shorter than the 2 s liveliness
lease: the plant and agent 2's neighbours time out (or are stopped by the
launcher when one of them did) with samples to agent 2 unacknowledged.
Asserted: the run ends, the plant says it kept its writers, and nothing of
the run is left."""
import os
import shutil
import signal
import time

from kairos_it import Launch, agent_pid, args, assert_no_leftovers, fail, new_run_id

a = args()
run_id = new_run_id()
out = os.path.join(a.work, "unacknowledged-teardown")
shutil.rmtree(out, ignore_errors=True)
with Launch(a, "paper-baseline.yaml", out, run_id, ["--step-timeout", "1", "--set", "time.horizon=60"]) as l:
    deadline = time.time() + 60
    while time.time() < deadline and not os.path.exists(os.path.join(out, "checkpoints", "agent-2.json")):
        time.sleep(0.05)
    stopped = agent_pid(run_id, 2)
    if stopped is None:
        fail("kairos-agent 2 did not start (no checkpoint within 60 s)")
    time.sleep(0.5)
    os.kill(stopped, signal.SIGSTOP)
    t0 = time.time()
    try:
        code, log = l.wait(timeout=90)
    finally:
        try:
            os.kill(stopped, signal.SIGKILL)
            os.kill(stopped, signal.SIGCONT)
        except OSError:
            pass
print(log[-3000:])
print(f"the launcher ended {time.time() - t0:.1f} s after agent 2 was stopped, exit {code}")
if code == 0:
    fail("the run completed although agent 2 was stopped with a 1 s step timeout")
with open(os.path.join(out, "logs", "kairos-plant.log")) as f:
    plant = f.read()
if "leaving with its writers kept" not in plant:
    fail("the plant left without keeping its writers, with samples to agent 2 unacknowledged:\n" + plant[-2000:])
assert_no_leftovers(run_id)
print("OK: the processes left at once with their writers kept; nothing of the run is left")
