"""Fault experiments on real processes.

1. Seeded bus faults (every kind at once) on the baseline: the lockstep run's
   telemetry and its refusal counters equal kairos-sim's value for value;
   kairos-sim with the same seed gives the same run, another seed another.
2. A corrupted value never reaches a controller: NaN in follower 2's status
   for 2 s is refused exactly (steps x readers) times, "not finite", and no
   non-finite value appears in the telemetry.
3. A kill and restart of agent 2 (scheduled, SIGKILL by kairos-launch): the
   plant reports the silent span with liveliness lost, the agent resumes with
   exactly the learned state it had on disk when it died, and the formation
   still meets its deadline; the refusals it counted before the crash are
   still in the run's account. No process is left behind, and no data-sharing
   segment (whose mutex a killed process could hold) was created."""
import json
import os

from yaml_free_graph import graph_of
from kairos_it import (Launch, args, assert_no_leftovers, compare_telemetry, datasharing_segments, fail, new_run_id,
                       run_sim, summary)

a = args()

BUS_FAULTS = ("faults.events=["
              "{kind: drop, topic: status, start: 1, duration: 59, probability: 0.2},"
              "{kind: corrupt, topic: status, source: 2, start: 5, duration: 2, value: nan},"
              "{kind: delay, topic: cmd, source: 1, start: 10, duration: 3, steps: 4},"
              "{kind: duplicate, topic: state, source: 3, start: 2, duration: 5},"
              "{kind: reorder, topic: leader, start: 3, duration: 4},"
              "{kind: freeze, topic: status, source: 4, start: 20, duration: 2},"
              "{kind: corrupt, topic: cmd, source: 3, start: 30, duration: 1, value: wrong_step}]")

# 1. lockstep == kairos-sim under seeded faults; the seed decides the run.
run_id = new_run_id()
dist = os.path.join(a.work, "faults-dist")
sim = os.path.join(a.work, "faults-sim")
with Launch(a, "paper-baseline.yaml", dist, run_id, ["--set", BUS_FAULTS, "--set", "faults.seed=11"]) as l:
    code, log = l.wait(timeout=180)
if code != 0:
    fail("the faulty distributed run failed:\n" + log)
assert_no_leftovers(run_id)
run_sim(a, "paper-baseline.yaml", sim, ["--set", BUS_FAULTS, "--set", "faults.seed=11"])
diff = compare_telemetry(os.path.join(dist, "telemetry.csv"), os.path.join(sim, "telemetry.csv"))
if diff:
    fail("faulty lockstep run differs from kairos-sim: " + diff)
sd, ss = summary(dist), summary(sim)
if sd["messages"]["rejected_by_reason"] != ss["messages"]["rejected_by_reason"]:
    fail(f"refusal counters differ: {sd['messages']['rejected_by_reason']} vs {ss['messages']['rejected_by_reason']}")
reasons = sd["messages"]["rejected_by_reason"]
for r in ["not finite", "from the future", "duplicate", "superseded"]:
    if reasons.get(r, 0) <= 0:
        fail(f"no sample refused as '{r}': {reasons}")
if sd["silent_agents"] != ss["silent_agents"]:
    fail(f"silent agents differ: {sd['silent_agents']} vs {ss['silent_agents']}")
print(f"OK: faulty lockstep run equals kairos-sim; refused {reasons}; held {sd['messages']['held_steps']} reader-steps")

# Checkpoints: the last one on disk holds the last step; files are written at
# most every 0.5 s of wall time (docs/faults.md), one of the newest state.
for i, ag in enumerate(sd["agents"], start=1):
    bus = ag["bus"]
    with open(os.path.join(dist, "checkpoints", f"agent-{i}.json")) as f:
        on_disk = json.load(f)
    if on_disk["step"] != bus["checkpoint_last_step"] or bus["checkpoint_last_step"] != sd["steps"]:
        fail(f"agent {i}: checkpoint on disk of step {on_disk['step']}, last taken {bus['checkpoint_last_step']}, run of {sd['steps']} steps")
    wall = sd["steps"] / sd["steps_per_second"]
    if not 1 <= bus["checkpoints_written"] <= bus["checkpoints_taken"] or bus["checkpoints_taken"] > wall / 0.5 + 3:
        fail(f"agent {i}: {bus['checkpoints_taken']} checkpoints taken, {bus['checkpoints_written']} written in {wall:.1f} s "
             "(at most one per 0.5 s expected)")
print(f"OK: every agent's last checkpoint holds step {sd['steps']}; checkpoints taken "
      f"{[ag['bus']['checkpoints_taken'] for ag in sd['agents']]} in {sd['steps'] / sd['steps_per_second']:.1f} s")

again = os.path.join(a.work, "faults-sim-again")
other = os.path.join(a.work, "faults-sim-seed12")
run_sim(a, "paper-baseline.yaml", again, ["--set", BUS_FAULTS, "--set", "faults.seed=11"])
run_sim(a, "paper-baseline.yaml", other, ["--set", BUS_FAULTS, "--set", "faults.seed=12"])
if compare_telemetry(os.path.join(sim, "telemetry.csv"), os.path.join(again, "telemetry.csv")):
    fail("the same seed gave another run")
if not compare_telemetry(os.path.join(sim, "telemetry.csv"), os.path.join(other, "telemetry.csv")):
    fail("another seed gave the same run: the seed does not reach the faults")
print("OK: seed 11 twice gives one run; seed 12 another")

# 2. A corrupted value is refused at every reader and never used.
adj, _ = graph_of(os.path.join(a.scenarios, "paper-baseline.yaml"))
readers_of_2 = sum(1 for row in adj if row[1] > 0)
corrupt = os.path.join(a.work, "corrupt-sim")
run_sim(a, "paper-baseline.yaml", corrupt, ["--set",
        "faults.events=[{kind: corrupt, topic: status, source: 2, start: 5, duration: 2, value: nan}]"])
sc = summary(corrupt)
got = sc["messages"]["rejected_by_reason"].get("not finite", 0)
if got != 200 * readers_of_2:
    fail(f"expected {200 * readers_of_2} refusals (200 steps x {readers_of_2} readers), got {got}: {sc['messages']}")
if sc["nonfinite_values"] != 0:
    fail(f"{sc['nonfinite_values']} non-finite values reached the telemetry")
print(f"OK: NaN status of follower 2 refused {got} times ({readers_of_2} readers x 200 steps), no non-finite value used")

# 3. Kill and restart an agent: it resumes with what it had learned.
run_id = new_run_id()
out = os.path.join(a.work, "kill-restart")
# NaN in agent 2's state for 0.3 s, long before the kill: 30 refusals that
# only its checkpoint can carry into the run's account. The kill at 10 s:
# checkpoints are at most 0.5 s of wall time apart, and with the kill at 4 s
# a run faster than 800 steps/s (a quiet host, 2026-12-17) reached it with
# only the step-0 checkpoint written, which holds no learned window.
kill = ("faults.events=[{kind: kill, process: agent, agent: 2, at: 10, restart_after: 1},"
        "{kind: corrupt, topic: state, source: 2, start: 1, duration: 0.3, value: nan}]")
segments_before = datasharing_segments()
with Launch(a, "paper-learned.yaml", out, run_id, ["--scale", "0.5", "--set", kill]) as l:
    code, log = l.wait(timeout=180)
if code != 0:
    fail("the kill-and-restart run failed:\n" + log)
assert_no_leftovers(run_id)
added = datasharing_segments() - segments_before
if added:
    fail(f"the run created {len(added)} Fast DDS data-sharing segments (data sharing should be off), e.g. {sorted(added)[0]}")
s = summary(out)
events = s.get("process_faults", [])
if not events or events[0]["killed_at_step"] is None or events[0]["restarted_at_step"] is None:
    fail(f"no kill and restart recorded: {events}")
silent = [x for x in s["silent_agents"] if x["agent"] == 2]
if not silent or not any(sp["liveliness_lost"] for sp in silent[0]["spans"]):
    fail(f"the plant did not report agent 2 silent with liveliness lost: {s['silent_agents']}")
ck = os.path.join(out, "checkpoints")
with open(os.path.join(ck, "agent-2.at-kill.json")) as f:
    at_kill = json.load(f)
with open(os.path.join(ck, "agent-2.restored.json")) as f:
    restored = json.load(f)
cleared = {"window", "window_points", "pending", "recent_chi", "recent_command", "recent_gain"}  # not contiguous: a Bellman integral cannot span the gap
for key in at_kill:
    if key not in cleared and at_kill[key] != restored[key]:
        fail(f"the restored agent's {key} differs from its checkpoint at the kill")
if len(restored["off_policy_windows"]) == 0:
    fail("the checkpoint at the kill holds no learned windows: the test proves nothing")
resumed = s["agents"][1]["bus"]["resumed"]
state_link = [l for l in s["agents"][1]["bus"]["links"] if l["topic"] == "kairos/plant/state/2"]
if len(state_link) != 1 or state_link[0]["rejected"].get("not finite", 0) != 30:
    fail(f"agent 2's state link should count the 30 NaN states refused before its crash: {state_link}")
if not s["deadline_met"]:
    fail(f"the formation missed its deadline after one kill and restart: {s['verdict']}")
print(f"OK: agent 2 killed at step {events[0]['killed_at_step']}, silent {silent[0]['silent_steps']} steps, resumed at "
      f"step {resumed['at_step']} with its {len(restored['off_policy_windows'])} windows and weights exactly as checkpointed "
      f"at step {restored['step']}; {s['verdict']}")
