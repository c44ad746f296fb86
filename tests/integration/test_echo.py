"""kairos-echo prints a running system's samples as JSON lines."""
import json
import os
import subprocess
import time

from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id

a = args()
run_id = new_run_id()
with Launch(a, "paper-baseline.yaml", os.path.join(a.work, "echo"), run_id, ["--set", "time.horizon=20"]) as l:
    time.sleep(1.0)
    r = subprocess.run([os.path.join(a.bin, "kairos-echo"), "--run-id", str(run_id), "--domain", str(a.domain), "-n", "5",
                        "--duration", "10", "kairos/agent/3/cmd"], capture_output=True, text=True, timeout=30)
    code, log = l.wait(timeout=120)
assert_no_leftovers(run_id)
if r.returncode != 0 or code != 0:
    fail(f"echo {r.returncode} {r.stderr}, run {code}")
lines = [json.loads(x) for x in r.stdout.splitlines()]
if len(lines) != 5:
    fail(f"expected 5 samples, got {len(lines)}")
steps = [x["step"] for x in lines]
if any(x["follower"] != 3 or x["run_id"] != run_id or len(x["u"]) != 2 for x in lines) or steps != sorted(steps):
    fail(f"bad samples: {lines}")
bad = subprocess.run([os.path.join(a.bin, "kairos-echo"), "kairos/nonsense"], capture_output=True, text=True, timeout=30)
if bad.returncode == 0 or "not a Kairos topic" not in bad.stderr:
    fail("an unknown topic is not refused clearly")
print("OK: echo printed", steps)
