"""A leader restarted while a pinned agent is down joins the run
(it.leader_rejoins_while_agent_down). paper-baseline, lockstep: pinned agent
1 is killed at 2 s and restarted 3 s later, the leader killed at 2.5 s and
restarted 0.5 s later. At 3 s the plant waits for the restarted leader; the
leader's start-up barrier awaited agent 1's reader, agent 1 was to come back
at 5 s, which the run never reached: every process waited until a timeout
and the run failed (kairos-agent-2 exit 4, seen before the fix). kairos-launch
now restarts the leader with --joining: after 1 s it awaits only the pinned
agents on the bus, and says which it does not. The run must complete (exit
0), the restarted leader must say it did not wait for kairos-agent-1 and not
for kairos-agent-4 (alive), and agent 1 must come back and finish.
"""
import os

from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id, summary

a = args()
out = os.path.join(a.work, "leader-rejoin")
run_id = new_run_id()
faults = ("faults.events=[{kind: kill, process: agent, agent: 1, at: 2, restart_after: 3},"
          "{kind: kill, process: leader, at: 2.5, restart_after: 0.5}]")
with Launch(a, "paper-baseline.yaml", out, run_id,
            ["--startup-timeout", "20", "--set", "time.horizon=8", "--set", faults]) as launch:
    code, log = launch.wait(timeout=150)
assert_no_leftovers(run_id)
if code != 0:
    fail(f"kairos-launch exit {code} (the leader restarted while agent 1 was down): {log[-2000:]}")
s = summary(out)
if not s["completed"] or s["steps"] != 800:
    fail(f"the run did not complete: completed {s['completed']}, {s['steps']} steps")
logs = os.path.join(out, "logs")
with open(os.path.join(logs, "kairos-leader.restart-1.log")) as f:
    leader = f.read()
if "not waiting for kairos-agent-1" not in leader:
    fail(f"the restarted leader did not say it joined without kairos-agent-1: {leader[-1500:]}")
if "not waiting for kairos-agent-4" in leader:
    fail("the restarted leader did not wait for kairos-agent-4, which was on the bus")
with open(os.path.join(logs, "kairos-agent-1.restart-1.log")) as f:
    agent1 = f.read()
if "finished at step 800" not in agent1:
    fail(f"agent 1 did not come back and finish: {agent1[-1500:]}")
print("OK: the leader restarted while pinned agent 1 was down joined the run without it; agent 1 came back; the run "
      "completed")
