"""Two runs on one host at the same time, on the same DDS domain with
different run ids, do not see each other: both equal their kairos-sim runs."""
import os

from kairos_it import Launch, args, assert_no_leftovers, compare_telemetry, fail, new_run_id, run_sim

a = args()
runs = []
for scale in ("1", "2"):
    run_sim(a, "paper-baseline.yaml", os.path.join(a.work, f"concurrent-sim-{scale}"), ["--scale", scale])
launches = []
try:
    for scale in ("1", "2"):
        rid = new_run_id()
        launches.append((scale, rid, Launch(a, "paper-baseline.yaml", os.path.join(a.work, f"concurrent-{scale}"), rid,
                                            ["--scale", scale])))
    for scale, rid, l in launches:
        code, log = l.wait(timeout=240)
        if code != 0:
            fail(f"run at scale {scale} failed: {log}")
        assert_no_leftovers(rid)
        diff = compare_telemetry(os.path.join(a.work, f"concurrent-sim-{scale}", "telemetry.csv"),
                                 os.path.join(a.work, f"concurrent-{scale}", "telemetry.csv"))
        if diff:
            fail(f"scale {scale}: {diff}")
finally:
    for _, _, l in launches:
        l.kill()
print("OK: two simultaneous runs on one domain, each identical to its kairos-sim run")
