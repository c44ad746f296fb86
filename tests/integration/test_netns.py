"""Namespace mode: every process in its own network namespace (its own
"host"), UDP only, joined by a bridge kairos-launch creates.

1. The paper baseline over multicast discovery across namespaces: its
   telemetry equals kairos-sim's (and so the loopback run's) value for value.
2. The same through a Fast DDS Discovery Server (started by the launcher in
   the switch namespace; every participant its client).
3. A network partition: agent 2's interface down for 5-8 s of run time. The
   plant notices through DDS and goes on without it; the agent rejoins at
   the plant's step when the network is back; the run completes.
4. A run that fails (an agent killed) still removes every namespace.
After each: no namespace, veth, bridge or process of the run is left."""
import os
import signal
import subprocess
import time

from kairos_it import Launch, agent_pid, args, assert_no_leftovers, compare_telemetry, fail, new_run_id, run_sim, summary

a = args()


def namespaces():
    r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    return [line.split()[0] for line in r.stdout.splitlines() if line.startswith("kairos-")]


def tag(run_id):
    return f"kairos-{run_id % 0xFFFFFF:06x}-"


before = set(namespaces())
sim = os.path.join(a.work, "netns-sim")
run_sim(a, "paper-baseline.yaml", sim, ["--set", "time.horizon=20"])
for name, extra in [("multicast", []), ("discovery-server", ["--discovery", "server"])]:
    run_id = new_run_id()
    out = os.path.join(a.work, "netns-" + name)
    t0 = time.time()
    with Launch(a, "paper-baseline.yaml", out, run_id, ["--isolation", "netns", "--set", "time.horizon=20", *extra]) as l:
        code, log = l.wait(timeout=240)
    wall = time.time() - t0
    assert_no_leftovers(run_id)
    left = [n for n in namespaces() if n.startswith(tag(run_id))]
    if left:
        subprocess.run(["ip", "netns", "delete", *left])
        fail(f"namespaces left after the {name} run: {left}")
    if code != 0:
        fail(f"the {name} run in namespaces failed:\n{log}")
    diff = compare_telemetry(os.path.join(out, "telemetry.csv"), os.path.join(sim, "telemetry.csv"))
    if diff:
        fail(f"namespace run ({name}) differs from kairos-sim: {diff}")
    s = summary(out)
    print(f"OK: {name} across {len(s['processes'])} namespaces equals kairos-sim; discovery {s['peer_wait_s']:.2f} s, "
          f"{s['steps_per_second']:.0f} steps/s, launch to first step {s.get('launch_to_first_step_s', 0):.2f} s, wall {wall:.1f} s")

# A partition: cut off, noticed, rejoined.
run_id = new_run_id()
out = os.path.join(a.work, "netns-partition")
with Launch(a, "paper-baseline.yaml", out, run_id,
            ["--isolation", "netns", "--partition", "kairos-agent-2:5:8", "--set", "time.horizon=30"]) as l:
    code, log = l.wait(timeout=240)
assert_no_leftovers(run_id)
if [n for n in namespaces() if n.startswith(tag(run_id))]:
    fail("namespaces left after the partition run")
if code != 0:
    fail("the partitioned run did not complete:\n" + log)
s = summary(out)
ev = [e for e in s.get("process_faults", []) if e.get("event") == "partitioned"]
if not ev or "up_at_step" not in ev[0]:
    fail(f"the partition was not performed: {s.get('process_faults')}")
silent = [x for x in s["silent_agents"] if x["agent"] == 2]
if not silent or not any(sp["liveliness_lost"] for sp in silent[0]["spans"]):
    fail(f"the plant did not notice agent 2 cut off: {s['silent_agents']}")
skipped = s["agents"][1]["bus"]["steps_skipped"]
if skipped <= 0:
    fail("agent 2 did not rejoin at the plant's step")
span = max(silent[0]["spans"], key=lambda sp: sp["steps"])
print(f"OK: agent 2 cut off at step {ev[0]['down_at_step']}, back at step {ev[0]['up_at_step']}; the plant held it silent "
      f"{span['from_s']:.2f}-{span['to_s']:.2f} s of run time (liveliness lost), it rejoined skipping {skipped} steps; {s['verdict']}")

# A failing run cleans up too.
run_id = new_run_id()
out = os.path.join(a.work, "netns-failing")
with Launch(a, "paper-baseline.yaml", out, run_id, ["--isolation", "netns", "--step-timeout", "5"]) as l:
    deadline = time.time() + 30
    victim = None
    while time.time() < deadline and victim is None:
        victim = agent_pid(run_id, 2)
        time.sleep(0.2)
    if victim is None:
        fail("kairos-agent 2 never started in its namespace")
    time.sleep(1.0)
    os.kill(victim, signal.SIGKILL)
    code, log = l.wait(timeout=60)
assert_no_leftovers(run_id)
left = [n for n in namespaces() if n.startswith(tag(run_id))]
if left:
    subprocess.run(["ip", "netns", "delete", *left])
    fail(f"namespaces left after a failed run: {left}")
if code == 0:
    fail("killing an agent in namespace mode did not fail the run")
if set(namespaces()) - before:
    fail(f"new namespaces left: {set(namespaces()) - before}")
print("OK: a failed namespace run removed all its namespaces and processes")

# A launcher whose reader went away (its parent killed, a closed terminal) and
# that is then stopped still removes its namespaces. It used to die of SIGPIPE
# on its first line to stderr and leave every namespace behind.
run_id = new_run_id()
out = os.path.join(a.work, "netns-no-reader")
cmd = [os.path.join(a.bin, "kairos-launch"), "--scenario", os.path.join(a.scenarios, "paper-baseline.yaml"), "--out", out,
       "--run-id", str(run_id), "--domain", str(a.domain), "--no-plots", "--isolation", "netns"]
p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
try:
    deadline = time.time() + 30
    while time.time() < deadline and not [n for n in namespaces() if n.startswith(tag(run_id))]:
        time.sleep(0.2)
    time.sleep(2.0)
    p.stdout.close()
    p.stderr.close()
    p.send_signal(signal.SIGTERM)
    p.wait(timeout=60)
finally:
    if p.poll() is None:
        p.kill()
        p.wait()
assert_no_leftovers(run_id)
left = [n for n in namespaces() if n.startswith(tag(run_id))]
if left:
    subprocess.run(["ip", "netns", "delete", *left])
    fail(f"a launcher stopped without a reader of its output left {len(left)} namespaces (exit {p.returncode})")
if p.returncode != 130:
    fail(f"a launcher stopped by SIGTERM without a reader of its output exited {p.returncode}, expected 130")
print("OK: a launcher without a reader of its output, stopped by SIGTERM, exited 130 and removed its namespaces")
