"""Lockstep recovers from a lost sample: agent 2 withholds its command of step
100 once; the plant notices the stall, repeats the step, the agent answers
the repeat, and the run still equals kairos-sim value for value. The
processes are started by hand here (no launcher), as a user spreading a run
over hosts would. 10 s of the scenario's 60: the drop is at step 100 (1 s),
and the 9 s after it show the run went on equal (CI time)."""
import os

from kairos_it import (args, assert_no_leftovers, compare_telemetry, fail, kairos_commands, new_run_id, run_by_hand, run_sim,
                       summary)

a = args()
sim_dir = os.path.join(a.work, "recovery-sim")
HORIZON = ["--set", "time.horizon=10"]
run_sim(a, "paper-baseline.yaml", sim_dir, HORIZON)
run_id = new_run_id()
run_dir = os.path.join(a.work, "recovery")
os.makedirs(run_dir, exist_ok=True)
common = ["--scenario", os.path.join(a.scenarios, "paper-baseline.yaml"), "--run-dir", run_dir, "--run-id", str(run_id),
          "--domain", str(a.domain), "--step-timeout", "5", *HORIZON]
codes = run_by_hand(kairos_commands(a, run_dir, common, [("kairos-plant", []), ("kairos-leader", []), ("kairos-attacker", []),
                                                         *[("kairos-agent", ["--id", str(i)]) for i in (1, 3, 4)],
                                                         ("kairos-agent", ["--id", "2", "--test-drop-command", "100"])]), 120)
assert_no_leftovers(run_id)
if any(codes):
    fail(f"exit codes {codes}")
s = summary(run_dir)
if s["messages"]["step_repeats"] < 1:
    fail("the plant never repeated a step: the drop did not happen or was not noticed")
diff = compare_telemetry(os.path.join(sim_dir, "telemetry.csv"), os.path.join(run_dir, "telemetry.csv"))
if diff:
    fail("telemetry differs: " + diff)
print(f"OK: recovered with {s['messages']['step_repeats']} repeat(s); telemetry identical to kairos-sim")
