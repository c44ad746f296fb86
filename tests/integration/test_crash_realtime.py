"""kill -9 of an agent by hand during a real-time run, with kairos-launch
--restart-crashed: the plant notices the loss through DDS (liveliness or
unmatch, not a timeout it guesses) and holds the last command, then applies
the silent-agent fallback beyond bus.hold_limit and reports the span;
the launcher restarts the agent with --resume; it rejoins from its checkpoint
and the run completes. No process is left behind."""
import os

from kairos_it import Launch, args, assert_no_leftovers, fail, kill_agent_by_hand, new_run_id, summary

a = args()


run_id = new_run_id()
out = os.path.join(a.work, "crash-realtime")
with Launch(a, "paper-baseline.yaml", out, run_id,
            ["--mode", "realtime", "--restart-crashed", "--set", "time.horizon=14"]) as l:
    kill_agent_by_hand(run_id, out, 3, wait=30)
    code, log = l.wait(timeout=90)
print(log)
assert_no_leftovers(run_id)
if code != 0:
    fail("the run did not complete after the crash and restart")
s = summary(out)
crashes = [e for e in s.get("process_faults", []) if e.get("event") == "crashed" and e["process"] == "kairos-agent-3"]
if not crashes or crashes[0].get("restarted_at_step") is None:
    fail(f"the launcher did not record restarting agent 3: {s.get('process_faults')}")
if s.get("writers_lost", {}).get("kairos/agent/3/cmd", 0) < 1:
    fail(f"the plant did not notice agent 3's command writer lost (DDS): {s.get('writers_lost')}")
silent = [x for x in s["silent_agents"] if x["agent"] == 3]
# Back within bus.hold_limit: the plant held its last command and it was never silent; later: a silent span.
gap = s["realtime"]["command_age_steps"]["max"]
if silent and not any(sp["liveliness_lost"] for sp in silent[0]["spans"]):
    fail(f"agent 3 silent without liveliness lost: {s['silent_agents']}")
if not silent and gap < 2:
    fail(f"no sign of the outage: no silent span and a largest command age of {gap} steps")
resumed = s["agents"][2]["bus"]["resumed"] if len(s["agents"]) > 2 else None
if not resumed or resumed.get("checkpoint") is None:
    fail(f"agent 3 did not resume from its checkpoint: {resumed}")
outage = (f"silent {max(silent[0]['spans'], key=lambda sp: sp['steps'])['steps']} steps (liveliness lost)" if silent
          else f"held its last command up to {gap:.0f} steps (back within hold_limit)")
print(f"OK: agent 3 killed by hand, writer lost per DDS, {outage}, restarted at step {crashes[0]['restarted_at_step']}, "
      f"resumed from its checkpoint of step {resumed['checkpoint_step']} at step {resumed['at_step']}; {s['verdict']}")
