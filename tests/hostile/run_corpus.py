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

# Command lines a user gets wrong: (arguments, exit status, what stderr must say).
paper = os.path.join(here, "..", "..", "deploy", "scenarios", "paper.yaml")
missing = os.path.join(a.work, "no-such-dir", "kairos.yaml")
CASES = [
    (["--scenario", paper, "--set", "learning.gamma1=1.5"], 1,
     "learning.gamma1 (from --set learning.gamma1=1.5): expected 0 < gamma1 < 1"),
    (["--scenario", paper, "--set", "no-equals-sign"], 2, "--set 'no-equals-sign': expected key=value"),
    (["--scenario", paper, "--scale", "-1"], 2, "'-1' is not a scaling >= 0"),
    (["--scenario", missing], 1, f"cannot open the scenario file {missing}: No such file or directory"),
]
for args, code, expect in CASES:
    r = subprocess.run([os.path.join(a.bin, "kairos-sim"), *args, "--out", os.path.join(a.work, "out"), "-q", "--no-plots"],
                       capture_output=True, text=True, timeout=60)
    name = " ".join(args[2:]) or args[1]
    if r.returncode != code:
        failures.append(f"kairos-sim {name}: exit status {r.returncode}, expected {code}: {r.stderr.strip()}")
    elif expect not in r.stderr:
        failures.append(f"kairos-sim {name}: the message does not mention '{expect}': {r.stderr.strip()}")
    elif len(r.stderr) > 400:
        failures.append(f"kairos-sim {name}: a message of {len(r.stderr)} characters: {r.stderr.strip()}")
    print(f"kairos-sim {name}: {r.stderr.strip()}")
# A --set that replaces a list of the file says so (and the run goes on).
r = subprocess.run([os.path.join(a.bin, "kairos-sim"), "--scenario", paper, "--set", "attacks=[]", "--set", "time.horizon=0.05",
                    "--out", os.path.join(a.work, "out-list"), "-q", "--no-plots"], capture_output=True, text=True, timeout=60)
said = r.stdout + r.stderr  # kairos-sim's log lines go to stdout
if r.returncode != 0 or said.count("--set attacks: replaces the scenario file's list of 4 entries") != 1:
    failures.append(f"--set attacks=[]: exit {r.returncode}, not warned exactly once that the file's list is replaced: {said.strip()}")

if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print(f"OK: {len(files)} malformed scenarios, each rejected with exit 1 and its own message; {len(CASES) + 1} command lines")
