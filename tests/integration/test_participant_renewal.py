"""A secure startup whose agent stalls renews its participant and runs:
agent 3's first participant joins a partition no peer uses
(--test-stall-participants 1), as a pair that never authenticates would
leave it; after --renew-participant-after it creates a new one, matches,
and the run equals kairos-sim value for value. Processes started by hand
(no launcher, so no startup retry), as a container deployment starts them;
one attempt (issue 15; docs/security.md, "participant renewal")."""
import os
import subprocess
import time

from kairos_it import (args, assert_no_leftovers, compare_telemetry, fail, kairos_commands, new_run_id, run_by_hand, run_sim,
                       summary)

a = args()
SCN = "paper-baseline.yaml"
HORIZON = "time.horizon=2"
sec = os.path.join(a.work, "renewal-security")
r = subprocess.run([os.path.join(a.bin, "kairos-launch"), "--scenario", os.path.join(a.scenarios, SCN), "--make-security", sec],
                   capture_output=True, text=True, timeout=120)
if r.returncode != 0:
    fail(f"--make-security failed: {r.stdout}{r.stderr}")
sim_dir = os.path.join(a.work, "renewal-sim")
run_sim(a, SCN, sim_dir, ["--set", HORIZON])
run_id = new_run_id()
run_dir = os.path.join(a.work, "renewal")
os.makedirs(run_dir, exist_ok=True)
common = ["--scenario", os.path.join(a.scenarios, SCN), "--set", HORIZON, "--run-dir", run_dir, "--run-id", str(run_id),
          "--domain", str(a.domain), "--security", sec, "--startup-timeout", "30"]
# Agents 2 and 4 wait for agent 3's status; with the default 5 s (+ stagger)
# agent 2 gave up first and renewed too, and a Fast DDS 2.9 assertion
# (StatelessWriter::matched_reader_add, c_Guid_Unknown) once aborted it in
# that second renewal (CI, 2026-12-17). So the others renew later, after
# 12 s (+ stagger): agent 3 has matched by then (6.3 s in CI), and a pair
# that Fast DDS leaves unauthenticated on its own (the plant and agent 4,
# CI, 2026-12-17, when they never renewed) is still renewed once, with at
# least 15 s left for the new participant.
commands = kairos_commands(a, run_dir, common, [("kairos-plant", []), ("kairos-leader", []), ("kairos-attacker", []),
                                                 *[("kairos-agent", ["--id", str(i), "--renew-participant-after", "12"])
                                                   for i in (1, 2, 4)],
                                                 ("kairos-agent", ["--id", "3", "--test-stall-participants", "1"])])
logs = [path for path, _ in commands]
t0 = time.time()
codes = run_by_hand(commands, 150, spacing=0.15)  # the launcher's spacing of a secure start
assert_no_leftovers(run_id)
if any(codes):
    tails = "".join(f"--- {p}\n" + open(p, errors="replace").read()[-1500:] for p in logs)
    fail(f"exit codes {codes}\n{tails}")
s = summary(run_dir)
renewals = [ag["bus"]["participant_renewals"] for ag in s["agents"]]
if not 1 <= renewals[2] <= 3:
    fail(f"agent 3 renewed its participant {renewals[2]} times (expected 1..3): {renewals}")
said = open(logs[-1], errors="replace").read()
if "kairos-agent 3" not in said or "creates its participant again (renewal 1" not in said:
    fail("agent 3 did not log its renewal:\n" + said[-2000:])
diff = compare_telemetry(os.path.join(sim_dir, "telemetry.csv"), os.path.join(run_dir, "telemetry.csv"))
if diff:
    fail("telemetry differs from kairos-sim: " + diff)
print(f"OK: agent 3's stalled participant renewed (renewals per agent {renewals}); one attempt, "
      f"telemetry identical to kairos-sim ({time.time() - t0:.1f} s)")
