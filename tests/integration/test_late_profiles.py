"""A Fast DDS profiles file that is empty when the process starts (a
ConfigMap mounted by podman kube play can be, for a moment) is loaded once
it is written; a malformed one still fails, with the transport's exit code
(5), within seconds (common/dds/src/participant.cpp)."""
import os
import shutil
import subprocess
import threading
import time

from kairos_it import args, fail

a = args()
d = os.path.join(a.work, "late-profiles")
shutil.rmtree(d, ignore_errors=True)
os.makedirs(d)
late = os.path.join(d, "late.xml")
open(late, "w").close()  # empty, as a ConfigMap file can be at first
source = os.path.join(a.scenarios, "..", "dds", "default.xml")
writer = threading.Timer(1.0, lambda: shutil.copyfile(source, late))
writer.start()
echo = [os.path.join(a.bin, "kairos-echo"), "--domain", str(a.domain), "--graph", "--duration", "0.3", "--transport"]
t0 = time.time()
r = subprocess.run(echo + [late], capture_output=True, text=True, timeout=60)
writer.join()
if r.returncode != 0 or "trying again" not in r.stdout + r.stderr:
    fail(f"profiles written 1 s late: exit {r.returncode}, {time.time() - t0:.1f} s:\n{r.stdout[-1500:]}{r.stderr[-1500:]}")
waited = time.time() - t0
bad = os.path.join(d, "bad.xml")
with open(bad, "w") as f:
    f.write("<profiles")
t0 = time.time()
r = subprocess.run(echo + [bad], capture_output=True, text=True, timeout=60)
if r.returncode != 5 or f"cannot load Fast DDS profiles from {bad}" not in r.stdout + r.stderr or time.time() - t0 > 8:
    fail(f"malformed profiles: exit {r.returncode} after {time.time() - t0:.1f} s:\n{r.stdout[-1500:]}{r.stderr[-1500:]}")
print(f"OK: profiles written 1 s late loaded ({waited:.1f} s in all); malformed ones refused, exit 5 in {time.time() - t0:.1f} s")
