"""The hostile-input corpus: every tests/hostile/*.yaml is a malformed
scenario whose first line says what its error must mention. kairos-sim must
reject each with exit status 1 (never 0, never a signal: no crash), a message
on stderr containing that text, and a message of its own (no two files give
the same one)."""
import argparse
import glob
import os
import subprocess
import sys

p = argparse.ArgumentParser()
p.add_argument("--bin", required=True)
p.add_argument("--work", required=True)
a = p.parse_args()
os.makedirs(a.work, exist_ok=True)
here = os.path.dirname(os.path.abspath(__file__))
files = sorted(glob.glob(os.path.join(here, "*.yaml")))
if len(files) < 30:
    print(f"FAIL: the corpus has {len(files)} files, fewer than 30")
    sys.exit(1)
failures, messages = [], {}
for path in files:
    with open(path) as f:
        first = f.readline()
    if not first.startswith("# expect: "):
        failures.append(f"{os.path.basename(path)}: no '# expect:' line")
        continue
    expect = first[len("# expect: "):].strip()
    r = subprocess.run([os.path.join(a.bin, "kairos-sim"), "--scenario", path, "--out", os.path.join(a.work, "out"),
                        "-q", "--no-plots"], capture_output=True, text=True, timeout=60)
    name = os.path.basename(path)
    if r.returncode < 0:
        failures.append(f"{name}: killed by signal {-r.returncode} (a crash)")
    elif r.returncode != 1:
        failures.append(f"{name}: exit status {r.returncode}, expected 1")
    elif expect not in r.stderr:
        failures.append(f"{name}: the message does not mention '{expect}': {r.stderr.strip()}")
    msg = r.stderr.strip()
    if msg in messages:
        failures.append(f"{name}: the same message as {messages[msg]}: {msg}")
    messages[msg] = name
    print(f"{name}: {msg}")
if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print(f"OK: {len(files)} malformed scenarios, each rejected with exit 1 and its own message")
