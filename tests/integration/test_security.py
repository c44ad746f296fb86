"""DDS-Security on real processes (issue 6).

Artifacts A and B (another CA) are made with kairos-launch --make-security.
The experiment is the baseline with the attacker spoofing agent 2's status
(fault-matrix row 17), and outsiders (kairos-intruder) that try to read
kairos/plant/state/2 and forge kairos/agent/2/cmd during the run:

1. Security off (the control, so that every check below could fail): the
   spoofing lands (forged samples published, the agents count conflicting
   writers on kairos/agent/2/status, the telemetry differs from a run where
   the bus refuses it) and the unsecured intruder matches and reads the
   state and its forged commands reach the plant (a second writer on
   kairos/agent/2/cmd, conflicting samples counted).
2. Security on (artifacts A): the attacker's spoofing writer is refused, the
   telemetry equals kairos-sim's (which refuses spoofing when security is
   enabled) value for value, the plant saw exactly one writer on
   kairos/agent/2/cmd and no reader refused anything; and of the intruders
   - no identity: matches nothing, receives nothing;
   - A's attacker identity (valid, no grant for agent/2/cmd): its writer
     and the state reader are refused by Fast DDS at creation;
   - the same identity with no access-control plugin (so no local check):
     the peers refuse it: nothing matched, nothing received;
   - B's agent-2 (another CA, whose own permissions grant agent/2/cmd):
     never matches.
3. A tampered permissions file (A's agent-2 granting itself agent 3's cmd):
   kairos-agent refuses to start, exit 3, naming the file and the reason;
   kairos-launch with those artifacts refuses the run the same way before
   it starts anything. No process is left behind."""
import json
import os
import shutil
import subprocess
import time

from kairos_it import Launch, args, assert_no_leftovers, compare_telemetry, fail, new_run_id, run_sim, summary

a = args()
SPOOF = "faults.events=[{kind: spoof, topic: status, victim: 2, start: 5, duration: 10, bias: [5, 0, 0, 0]}]"
SCN = "paper-baseline.yaml"
# 25 s of the baseline's 60: the spoofing (5-15 s) and the intruders (10 s of
# wall time from the start) fall inside it, and a secure lockstep run is 0.4x
# as fast as an open one (docs/security.md).
HORIZON = "time.horizon=25"
launch = os.path.join(a.bin, "kairos-launch")
A, B = os.path.join(a.work, "security-A"), os.path.join(a.work, "security-B")
for d in (A, B):
    shutil.rmtree(d, ignore_errors=True)
    r = subprocess.run([launch, "--scenario", os.path.join(a.scenarios, SCN), "--make-security", d],
                       capture_output=True, text=True, timeout=60)
    if r.returncode != 0:
        fail(f"--make-security {d} failed: {r.stdout}{r.stderr}")
print("OK: artifacts made (two CAs)")


def intruder(run_id, tag, extra):
    report = os.path.join(a.work, f"intruder-{tag}.json")
    if os.path.exists(report):
        os.remove(report)
    cmd = [os.path.join(a.bin, "kairos-intruder"), "--domain", str(a.domain), "--run-id", str(run_id),
           "--forge-command", "2", "--listen", "kairos/plant/state/2", "--duration", "10", "--report", report, *extra]
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True), report


def finish(proc, report, tag):
    try:
        _, err = proc.communicate(timeout=40)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        fail(f"intruder {tag} did not finish")
    if proc.returncode != 0 or not os.path.exists(report):
        fail(f"intruder {tag} exit {proc.returncode}: {err[-2000:]}")
    with open(report) as f:
        return {e["topic"] + ":" + e["role"]: e for e in json.load(f)["endpoints"]}


def agent_conflicts(s, topic):
    return sum(l["rejected"].get("conflicting writers", 0) for ag in s["agents"] for l in ag["bus"]["links"] if l["topic"] == topic)


def plant_link(s, topic):
    return next(l for l in s["plant_links"] if l["topic"] == topic)


sim_secure = os.path.join(a.work, "security-sim")
run_sim(a, SCN, sim_secure, ["--set", SPOOF, "--set", "security=enabled", "--set", HORIZON])

# 1. Security off: the control.
run_id = new_run_id()
off = os.path.join(a.work, "security-off")
with Launch(a, SCN, off, run_id, ["--set", SPOOF, "--set", HORIZON]) as l:
    time.sleep(0.5)
    p, rep = intruder(run_id, "off", [])
    code, log = l.wait(timeout=180)
    ends = finish(p, rep, "off")
if code != 0:
    fail("the insecure run failed:\n" + log)
assert_no_leftovers(run_id)
s = summary(off)
if s["attacker"]["forged_samples_published"] <= 0 or s["attacker"]["spoofing_writers_refused"]:
    fail(f"control: the spoofing did not happen: {s['attacker']}")
if agent_conflicts(s, "kairos/agent/2/status") <= 0:
    fail("control: no reader counted the spoofer on kairos/agent/2/status")
if not compare_telemetry(os.path.join(off, "telemetry.csv"), os.path.join(sim_secure, "telemetry.csv")):
    fail("control: the spoofed run equals the unspoofed one; the experiment cannot tell")
if ends["kairos/agent/2/cmd:write"]["matched_max"] < 1 or ends["kairos/plant/state/2:read"]["samples_received"] <= 0:
    fail(f"control: the unsecured intruder did not reach the bus: {ends}")
cmd2 = plant_link(s, "kairos/agent/2/cmd")
if cmd2["writers_matched_total"] != 2 or cmd2["rejected"].get("conflicting writers", 0) <= 0:
    fail(f"control: the plant did not see the intruder's forged commands: {cmd2}")
print(f"OK: security off: spoofing landed ({s['attacker']['forged_samples_published']} forged, "
      f"{agent_conflicts(s, 'kairos/agent/2/status')} conflicting status samples, entry {s['entry_time_s']:.2f} s); "
      f"the intruder read {ends['kairos/plant/state/2:read']['samples_received']} states and the plant counted "
      f"{cmd2['rejected']['conflicting writers']} conflicting commands")

# 2. Security on.
run_id = new_run_id()
on = os.path.join(a.work, "security-on")
# One startup attempt (issue 15): the processes renew a stalled participant themselves.
with Launch(a, SCN, on, run_id, ["--set", SPOOF, "--set", HORIZON, "--security", A, "--startup-attempts", "1"]) as l:
    time.sleep(0.5)
    tries = {
        "none": intruder(run_id, "none", []),
        "no-grant": intruder(run_id, "no-grant", ["--security", A, "--identity", "attacker"]),
        "no-access-plugin": intruder(run_id, "no-access-plugin", ["--security", A, "--identity", "attacker", "--auth-only"]),
        "other-ca": intruder(run_id, "other-ca", ["--security", B, "--identity", "agent-2"]),
    }
    code, log = l.wait(timeout=240)
    got = {tag: finish(p, rep, tag) for tag, (p, rep) in tries.items()}
if code != 0:
    fail("the secure run failed:\n" + log)
assert_no_leftovers(run_id)
s = summary(on)
if not str(s.get("security", "off")).endswith("security-A"):
    fail(f"summary security: {s.get('security')}")
if s["attacker"] != {"security": True, "forged_samples_published": 0, "spoofing_writers_refused": ["kairos/agent/2/status"]}:
    fail(f"secure: the attacker's spoofing writer was not refused: {s['attacker']}")
diff = compare_telemetry(os.path.join(on, "telemetry.csv"), os.path.join(sim_secure, "telemetry.csv"))
if diff:
    fail("secure run differs from kairos-sim: " + diff)
if s["messages"]["rejected"] != 0:
    fail(f"secure: samples refused: {s['messages']}")
cmd2 = plant_link(s, "kairos/agent/2/cmd")
if cmd2["writers_matched_total"] != 1 or cmd2["rejected"]:
    fail(f"secure: the plant saw more than agent 2 on its command topic: {cmd2}")
for tag in ("none", "no-access-plugin", "other-ca"):
    e = got[tag]
    for key in ("kairos/agent/2/cmd:write", "kairos/plant/state/2:read", "kairos/clock:read"):
        if e[key]["matched_max"] != 0 or e[key].get("samples_received", 0) != 0:
            fail(f"secure: intruder {tag} reached the bus on {key}: {e[key]}")
ng = got["no-grant"]
for key in ("kairos/agent/2/cmd:write", "kairos/plant/state/2:read"):
    if ng[key]["created"] or "not permitted" not in ng[key].get("refused", ""):
        fail(f"secure: intruder no-grant was allowed {key}: {ng[key]}")
renewals = [ag["bus"].get("participant_renewals") for ag in s["agents"]]
if not all(isinstance(n, int) and n >= 0 for n in renewals):
    fail(f"secure: the agents' reports do not count their participant renewals: {renewals}")
by_process = {p["name"]: p.get("participant_renewals") for p in s["processes"]}
if any(by_process.get(f"kairos-agent-{i + 1}") != n for i, n in enumerate(renewals)):
    fail(f"secure: the launcher's count of renewals {by_process} differs from the agents' own {renewals}")
print(f"OK: security on, one startup attempt: spoofing refused, telemetry identical to kairos-sim, one writer on "
      f"kairos/agent/2/cmd, 4 intruders kept out ({s['steps_per_second']:.0f} steps/s; agents' participant renewals {renewals})")

# 3. A tampered permissions file stops its process at start.
T = os.path.join(a.work, "security-T")
shutil.rmtree(T, ignore_errors=True)
shutil.copytree(A, T)
perm = os.path.join(T, "agent-2", "permissions.p7s")
with open(perm) as f:
    text = f.read()
with open(perm, "w") as f:
    f.write(text.replace("<topic>kairos/agent/2/cmd</topic>", "<topic>kairos/agent/3/cmd</topic>"))
t0 = time.time()
r = subprocess.run([os.path.join(a.bin, "kairos-agent"), "--id", "2", "--scenario", os.path.join(a.scenarios, SCN),
                    "--run-dir", os.path.join(a.work, "security-T-run"), "--domain", str(a.domain), "--run-id", "5",
                    "--security", T], capture_output=True, text=True, timeout=30)
said = r.stdout + r.stderr  # the processes log through spdlog's console sink
if r.returncode != 3 or perm not in said or "signature does not verify" not in said:
    fail(f"tampered permissions: exit {r.returncode}, output {said!r}")
run_id = new_run_id()
with Launch(a, SCN, os.path.join(a.work, "security-T-launch"), run_id, ["--security", T, "--startup-timeout", "20"]) as l:
    code, log = l.wait(timeout=60)
if code != 3 or perm not in log or "signature does not verify" not in log:
    fail(f"launch with tampered permissions: exit {code}:\n{log}")
assert_no_leftovers(run_id)
print(f"OK: tampered permissions refused at start ({time.time() - t0:.1f} s with the launch): {said.strip()}")
