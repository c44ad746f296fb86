"""kill -9 of an agent by hand during a real-time run, with kairos-launch
--restart-crashed: the plant notices the loss through DDS liveliness (not a
timeout it guesses), applies the silent-agent fallback and reports the span;
the launcher restarts the agent with --resume; it rejoins from its checkpoint
and the run completes. No process is left behind."""
import os
import signal
import time

from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id, run_processes, summary

a = args()


def agent_pid(run_id, i):
    for pid in run_processes(run_id):
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            argv = [x.decode() for x in f.read().split(b"\0") if x]
        if os.path.basename(argv[0]) == "kairos-agent" and "--id" in argv and argv[argv.index("--id") + 1] == str(i):
            return pid
    return None


run_id = new_run_id()
out = os.path.join(a.work, "crash-realtime")
with Launch(a, "paper-baseline.yaml", out, run_id,
            ["--mode", "realtime", "--restart-crashed", "--set", "time.horizon=14"]) as l:
    deadline = time.time() + 30
    while time.time() < deadline and not os.path.exists(os.path.join(out, "checkpoints", "agent-3.json")):
        time.sleep(0.1)
    time.sleep(3.0)
    pid = agent_pid(run_id, 3)
    if pid is None:
        fail("kairos-agent 3 is not running")
    os.kill(pid, signal.SIGKILL)
    killed_at = time.time()
    code, log = l.wait(timeout=90)
print(log)
assert_no_leftovers(run_id)
if code != 0:
    fail("the run did not complete after the crash and restart")
s = summary(out)
crashes = [e for e in s.get("process_faults", []) if e.get("event") == "crashed" and e["process"] == "kairos-agent-3"]
if not crashes or crashes[0].get("restarted_at_step") is None:
    fail(f"the launcher did not record restarting agent 3: {s.get('process_faults')}")
silent = [x for x in s["silent_agents"] if x["agent"] == 3]
if not silent or not any(sp["liveliness_lost"] for sp in silent[0]["spans"]):
    fail(f"the plant did not report agent 3 silent with liveliness lost: {s['silent_agents']}")
resumed = s["agents"][2]["bus"]["resumed"] if len(s["agents"]) > 2 else None
if not resumed or resumed.get("checkpoint") is None:
    fail(f"agent 3 did not resume from its checkpoint: {resumed}")
span = max(silent[0]["spans"], key=lambda sp: sp["steps"])
print(f"OK: agent 3 killed by hand, silent {span['from_s']:.2f}-{span['to_s']:.2f} s of run time (liveliness lost), "
      f"restarted at step {crashes[0]['restarted_at_step']}, resumed from its checkpoint of step "
      f"{resumed['checkpoint_step']} at step {resumed['at_step']}; {s['verdict']}")
