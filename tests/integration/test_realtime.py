"""Real-time mode runs the paper scenario at 100 Hz to the end, and its
summary carries the latency and command-age figures."""
import os

from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id, summary


def extra(p):
    p.add_argument("--horizon", default="60")


a = args(extra)
run_id = new_run_id()
out = os.path.join(a.work, "realtime")
with Launch(a, "paper-baseline.yaml", out, run_id, ["--mode", "realtime", "--set", f"time.horizon={a.horizon}"]) as l:
    code, log = l.wait(timeout=float(a.horizon) * 2 + 60)
print(log)
assert_no_leftovers(run_id)
if code != 0:
    fail(f"exit {code}")
s = summary(out)
rt = s.get("realtime")
if not rt or s["mode"] != "realtime" or not s["completed"]:
    fail("no real-time figures")
steps = s["steps"]
lat = rt["command_latency_ms"]
for k in ("p50", "p99", "max"):
    if lat[k] is None or not lat[k] > 0:
        fail(f"latency {k} missing: {lat}")
# The plant times every command's first arrival, a late one too, so the count
# does not hang on the machine's load: each follower-step that applied its
# own step's command was timed (but for a command that came in the
# microseconds between the last collection and the step's decision), and a
# late command adds one more. (A command overwritten unseen in the reader,
# which keeps the last sample only, is neither.)
follower_steps = 4 * (steps + 1)
in_time = follower_steps - rt["stale_command_steps"] - rt["missing_command_steps"]
if lat["samples"] > follower_steps:
    fail(f"{lat['samples']} latency samples for {follower_steps} follower-steps: a command timed twice")
if lat["samples"] < in_time - 0.01 * follower_steps:
    fail(f"only {lat['samples']} latency samples for {in_time} follower-steps that applied their own step's command")
# Before its first command the plant applies zero to a follower; longer than
# the hold limit, and the follower would count as silent.
if rt["missing_command_steps"] > 4 * rt["hold_limit_s"] * rt["rate_hz"]:
    fail(f"agents silent too long: {rt}")
if s["nonfinite_values"] != 0:
    fail("non-finite telemetry")
print(f"OK: {steps} steps at {rt['rate_hz']:.0f} Hz; {lat['samples']} commands timed, {in_time} applied in time; "
      f"latency p50 {lat['p50']:.3f} ms, p99 {lat['p99']:.3f} ms, "
      f"max {lat['max']:.3f} ms; stale {rt['stale_command_steps']}, overruns {rt['overrun_steps']}; {s['verdict']}")
