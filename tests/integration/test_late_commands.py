"""Real time with a late agent: agent 2 writes every command 15 ms after
computing it, so each reaches the plant after its 10 ms period, when its step
is already applied. The plant must still time them: its latency figures are
of every command's first arrival, not only of those that came in time
(docs/runtime.md), and use each at the next step as a held command
(docs/faults.md) rather than treat agent 2 as silent. The processes are started by hand (no launcher)."""
import os

from kairos_it import args, assert_no_leftovers, fail, kairos_commands, new_run_id, run_by_hand, summary

DELAY_MS = 15.0
a = args()
run_id = new_run_id()
run_dir = os.path.join(a.work, "late-commands")
os.makedirs(run_dir, exist_ok=True)
common = ["--scenario", os.path.join(a.scenarios, "paper-baseline.yaml"), "--run-dir", run_dir, "--run-id", str(run_id),
          "--domain", str(a.domain), "--mode", "realtime", "--set", "time.horizon=5"]
codes = run_by_hand(kairos_commands(a, run_dir, common, [("kairos-plant", []), ("kairos-leader", []), ("kairos-attacker", []),
                                                         *[("kairos-agent", ["--id", str(i)]) for i in (1, 3, 4)],
                                                         ("kairos-agent", ["--id", "2", "--test-delay-command", str(DELAY_MS)])]),
                    120)
assert_no_leftovers(run_id)
if any(codes):
    fail(f"exit codes {codes} (logs in {run_dir})")
s = summary(run_dir)
rt = s["realtime"]
lat = rt["command_latency_ms"]
steps = s["steps"]
follower_steps = 4 * (steps + 1)
in_time = follower_steps - rt["stale_command_steps"] - rt["missing_command_steps"]
# Each command of agent 2 arrives at the earliest DELAY_MS after its state
# left, after its period: the plant uses it at the next step, as a held
# command (docs/faults.md), so agent 2 is late, not silent.
links = {l["topic"]: l for l in s["plant_links"]}
cmd2 = links["kairos/agent/2/cmd"]
# (All of them but for a plant preempted past its period's end, which then
# decides with a command that came after the period.)
if cmd2["accepted"] < 0.25 * steps or cmd2["late"] < 0.9 * cmd2["accepted"]:
    fail(f"agent 2's commands: {cmd2} (want its accepted commands late, and at least a quarter of the steps)")
if rt["missing_command_steps"] > rt["hold_limit_s"] * rt["rate_hz"]:
    fail(f"{rt['missing_command_steps']} follower-steps without a command: the late ones were not used")
# Every late command was timed at its first arrival, beside those in time.
late = sum(l["late"] for t, l in links.items() if t.endswith("/cmd"))
late_timed = lat["samples"] - in_time
if late_timed < late - 0.01 * follower_steps:  # slack: an in-time command that came between the last collection and the decision
    fail(f"{lat['samples']} commands timed, {in_time} of them applied in time: only {late_timed} others, for {late} late "
         f"commands used")
if lat["samples"] > follower_steps:
    fail(f"{lat['samples']} latency samples for {follower_steps} follower-steps: a command timed twice")
# One command in six or more (agent 2's) is at least DELAY_MS late, so p99 is too.
if not lat["p99"] >= DELAY_MS:
    fail(f"latency p99 {lat['p99']} ms with agent 2's commands {DELAY_MS} ms late or more: the late ones are left out")
print(f"OK: {lat['samples']} commands timed ({in_time} in time, {late} late ones used, {cmd2['late']} of them agent 2's); "
      f"p50 {lat['p50']:.2f} ms, p99 {lat['p99']:.2f} ms")
