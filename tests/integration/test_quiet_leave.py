"""A run's process leaves without disposing its DDS participant.

Fast DDS 2.9 can abort a process that removes a peer on that peer's dispose
while the peer's lease timer fires (PDP::check_remote_participant_liveliness;
1 of 10 runs with 32 followers, docs/deploy.md). Kairos's run processes
therefore end without a dispose (ParticipantOptions::leave_quietly), and
their peers drop them when the lease (3 s) expires, on the timer's thread.

`kairos-echo --graph` watches a kairos-leader that finds no plant, twice:
once it gives up after 1 s (exit 4, the error path of process_main), once
it is stopped by SIGTERM (exit 130, the normal return). Both times the
watcher must see the leader leave by "lease expired", not "disposed".

Then a kairos-agent and a kairos-plant that find no peers are stopped by
SIGTERM while they wait: a stop, exit 130, not the peer timeout's 4.
"""
import json
import os
import signal
import subprocess
import time

from kairos_it import args, fail, new_run_id

a = args()
scenario = os.path.join(a.scenarios, "paper-baseline.yaml")
echo = os.path.join(a.bin, "kairos-echo")


def ends_with(p, what, expected):
    """Waits up to 30 s for `p` to end and checks its exit code."""
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        fail(f"{what} did not end within 30 s")
    if p.returncode != expected:
        fail(f"{what}: exit {p.returncode}, expected {expected}:\n{err}")


def watch_a_leader(how):
    run_id = new_run_id()
    common = ["--domain", str(a.domain), "--run-id", str(run_id)]
    procs = []
    try:
        watcher = subprocess.Popen([echo, "--graph", *common, "--duration", "9"], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True)
        procs.append(watcher)
        time.sleep(1.0)
        timeout = "1" if how == "timeout" else "30"
        leader = subprocess.Popen([os.path.join(a.bin, "kairos-leader"), "--scenario", scenario, "--run-dir", a.work,
                                   *common, "--startup-timeout", timeout], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.PIPE, text=True)
        procs.append(leader)
        if how == "sigterm":
            time.sleep(2.0)
            leader.send_signal(signal.SIGTERM)
        expected = 4 if how == "timeout" else 130
        ends_with(leader, f"kairos-leader ({how})", expected)
        out, err = watcher.communicate(timeout=30)
        if watcher.returncode != 0:
            fail(f"kairos-echo --graph failed: {err}")
        node = json.loads(out).get("kairos-leader")
        if node is None:
            fail(f"the watcher never discovered kairos-leader ({how}): {out}")
        if node.get("left") != "lease expired":
            fail(f"kairos-leader ({how}, exit {expected}) left by {node.get('left', 'nothing seen')!r}, expected "
                 f"'lease expired': a run process must not dispose its participant")
        print(f"OK: kairos-leader ({how}, exit {expected}) left by lease expiry, without a dispose")
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGKILL)
                p.wait()


watch_a_leader("timeout")
watch_a_leader("sigterm")


def stopped_while_waiting(exe, extra):
    run_id = new_run_id()
    p = subprocess.Popen([os.path.join(a.bin, exe), "--scenario", scenario, "--run-dir", a.work, "--domain", str(a.domain),
                          "--run-id", str(run_id), "--startup-timeout", "30", *extra],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.5)
        p.send_signal(signal.SIGTERM)
        ends_with(p, f"{exe} stopped by SIGTERM while waiting for peers", 130)
        print(f"OK: {exe} stopped by SIGTERM while waiting for peers exited 130")
    finally:
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait()


stopped_while_waiting("kairos-agent", ["--id", "2"])
stopped_while_waiting("kairos-plant", [])
