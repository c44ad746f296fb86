"""Killing a process mid-run ends the run with a clear message naming it,
within the timeout, and leaves no process behind; a process that fails with
a message has the end of its log shown with the failure; Ctrl-C (SIGINT to
the launcher) stops every process cleanly."""
import os
import signal
import time

from kairos_it import Launch, args, assert_no_leftovers, bin_dir_replacing, fail, new_run_id, pid_named, summary

a = args()


for victim in ["kairos-agent-2", "kairos-leader"]:
    run_id = new_run_id()
    out = os.path.join(a.work, "kill-" + victim)
    with Launch(a, "paper-baseline.yaml", out, run_id, ["--step-timeout", "5"]) as l:
        time.sleep(2.0)
        pid = pid_named(run_id, victim)
        if pid is None:
            fail(f"{victim} is not running")
        os.kill(pid, signal.SIGKILL)
        t0 = time.time()
        code, log = l.wait(timeout=30)
        elapsed = time.time() - t0
    print(log)
    if code == 0:
        fail(f"killing {victim} did not fail the run")
    s = summary(out)
    if victim not in s.get("failure", "") or "signal 9" not in s["failure"]:
        fail(f"the failure does not name {victim}: {s.get('failure')}")
    if victim not in log:
        fail("the launcher's output does not name the victim")
    if s.get("deadline_met"):
        fail("an interrupted run claims its deadline")
    assert_no_leftovers(run_id)
    print(f"OK: killing {victim} ended the run in {elapsed:.2f} s: {s['failure']}")

# A process that fails with a message: the launcher shows the end of its log,
# so the cause is in the terminal (and in CI's output), not only on disk.
# The leader is replaced by a script that says why it fails and exits 6.
fake = bin_dir_replacing(a, os.path.join(a.work, "fake-bin"), "kairos-leader",
                         "#!/bin/sh\necho 'kairos-leader: first line'\necho 'kairos-leader: the reason it failed' >&2\nexit 6\n")
run_id = new_run_id()
with Launch(a, "paper-baseline.yaml", os.path.join(a.work, "failing-leader"), run_id, ["--bin-dir", fake]) as l:
    code, log = l.wait(timeout=60)
if code == 0:
    fail("a leader exiting 6 did not fail the run")
if "kairos-leader (pid" not in log or "exit 6" not in log:
    fail(f"the failure does not name the leader and its exit status:\n{log}")
if "  | kairos-leader: first line\n  | kairos-leader: the reason it failed" not in log:
    fail(f"the launcher's output does not show the end of the leader's log:\n{log}")
assert_no_leftovers(run_id)
print("OK: a failing leader's last log lines are shown with the failure")

# Ctrl-C: the launcher forwards a clean stop; every process exits by itself.
run_id = new_run_id()
out = os.path.join(a.work, "interrupt")
with Launch(a, "paper-baseline.yaml", out, run_id) as l:
    time.sleep(2.0)
    l.proc.send_signal(signal.SIGINT)
    code, log = l.wait(timeout=30)
if code != 130:
    fail(f"Ctrl-C: exit {code}, expected 130\n{log}")
s = summary(out)
bad = [p for p in s["processes"] if "signal" in p["exit_status"]]
if bad:
    fail(f"processes were killed instead of stopping cleanly: {bad}")
if "INTERRUPTED" not in s["verdict"]:
    fail(f"verdict: {s['verdict']}")
assert_no_leftovers(run_id)
print("OK: Ctrl-C stopped every process cleanly:", [p["exit_status"] for p in s["processes"]])
