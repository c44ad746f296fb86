"""A gated recorder that dies at start-up fails the run at once, naming it
(it.record_dies_at_startup). In lockstep and real time the plant waits
before step 0 for the recorder's clock reader (kairos-record --gate,
--clock-readers); a recorder that ended before then left the plant to wait
out its --startup-timeout and fail with exit 4 naming a missing reader of
kairos/clock, which hid the recorder's own error (seen in CI: 'database is
locked' at the recorder's start). A stand-in kairos-record (a --bin-dir
wrapper) prints the recorder's ready line and an error, and exits 1. The
launcher must exit 1 naming kairos-record and its error, before the plant's
start-up timeout (60 s here) could have ended the run, and leave nothing
running. Then the same with a recorder that dies while the run is under
way: that run goes on to the end (the recording is a service).
"""
import os
import time

from kairos_it import Launch, args, assert_no_leftovers, bin_dir_replacing, fail, new_run_id

a = args()
STARTUP_TIMEOUT = 60
real = os.path.join(os.path.abspath(a.bin), "kairos-record")
dies_at_start = bin_dir_replacing(a, os.path.join(a.work, "record-dies-bin"), "kairos-record",
                                  "#!/bin/sh\necho 'kairos-record: recording (stand-in)' >&2\nsleep 0.3\n"
                                  "echo 'kairos-record: bus.sqlite: CREATE TABLE meta(...): database is locked' >&2\nexit 1\n")
for mode in ("lockstep", "realtime"):
    out = os.path.join(a.work, f"record-dies-{mode}")
    run_id = new_run_id()
    t0 = time.monotonic()
    with Launch(a, "paper-baseline.yaml", out, run_id,
                ["--mode", mode, "--record", "--bin-dir", dies_at_start, "--startup-timeout", str(STARTUP_TIMEOUT),
                 "--set", "time.horizon=2"]) as launch:
        code, log = launch.wait(timeout=STARTUP_TIMEOUT + 60)
    took = time.monotonic() - t0
    assert_no_leftovers(run_id)
    if code != 1:
        fail(f"{mode}: the recorder died at start-up and kairos-launch exited {code}, not 1: {log[-1500:]}")
    if "kairos-record" not in log or "before the run began" not in log or "database is locked" not in log:
        fail(f"{mode}: kairos-launch did not name the recorder, that it ended before the run began, and its error: "
             f"{log[-1500:]}")
    if took >= STARTUP_TIMEOUT:
        fail(f"{mode}: kairos-launch took {took:.0f} s, as long as the plant's start-up timeout: it waited for the "
             f"dead recorder")
    if os.path.exists(os.path.join(out, "telemetry.csv")):
        fail(f"{mode}: the run began although its gated recorder was dead")
    print(f"OK: {mode}: a recorder dead at start-up failed the run after {took:.1f} s, naming it and its error")

# A recorder that dies once the run is under way: the run goes on.
# The stand-in runs the real recorder and SIGKILLs it 2 s after the run
# began (the plant's telemetry.csv beside the recording it was given).
dies_later = bin_dir_replacing(a, os.path.join(a.work, "record-dies-later-bin"), "kairos-record",
                               "#!/bin/sh\nprev=''; for x in \"$@\"; do [ \"$prev\" = --out ] && dir=$(dirname \"$x\"); "
                               "prev=$x; done\n"
                               f"{real} \"$@\" &\npid=$!\n"
                               "n=0; while [ ! -e \"$dir/telemetry.csv\" ] && [ $n -lt 600 ]; do sleep 0.1; n=$((n+1)); done\n"
                               "sleep 2\nkill -9 $pid\nexit 1\n")
out = os.path.join(a.work, "record-dies-later")
run_id = new_run_id()
with Launch(a, "paper-baseline.yaml", out, run_id,
            ["--mode", "realtime", "--record", "--bin-dir", dies_later, "--set", "time.horizon=5"]) as launch:
    code, log = launch.wait(timeout=120)
assert_no_leftovers(run_id)
if not os.path.exists(os.path.join(out, "telemetry.csv")):
    fail(f"the run with a recorder that dies 2 s in did not begin (exit {code}): {log[-1500:]}")
if code != 0:
    fail(f"a recorder that died mid-run failed the run (exit {code}): {log[-1500:]}")
print("OK: a recorder that died mid-run left the run to finish (exit 0)")
