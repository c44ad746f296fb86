"""A lockstep distributed run (N + 3 processes over Fast DDS) reproduces
kairos-sim: identical telemetry.csv, value for value. With --secure the run
uses DDS-Security (artifacts made by the launcher in the run directory), so a
secure run equals the insecure ones, which equal kairos-sim. With --planned
every agent plans its transient (critic.initial_from "transient_plan", as
deploy/episodes.py's planned episodes) and the agents' transient reports
equal kairos-sim's too. With --drop P the run goes over the loopback of a
network namespace this test creates, whose firewall drops each UDP datagram
with probability P: DDS's own retransmission and the step protocol's repeats
recover every lost sample, and the telemetry still equals kairos-sim's."""
import json
import os
import subprocess

from kairos_it import Launch, args, assert_no_leftovers, compare_telemetry, fail, new_run_id, run_sim, summary


def extra(p):
    p.add_argument("--scenario", required=True)
    p.add_argument("--scale", default="1")
    p.add_argument("--transport", default="default")
    p.add_argument("--secure", action="store_true")
    p.add_argument("--planned", type=int, metavar="N", help="plan the transient of all N followers")
    p.add_argument("--horizon", type=float, help="time.horizon [s] for both runs (default: the scenario's)")
    p.add_argument("--drop", type=float, help="drop this fraction of the UDP datagrams (a namespace's loopback)")


a = args(extra)
tag = f"{os.path.splitext(a.scenario)[0]}-s{a.scale}-{a.transport}" + ("-secure" if a.secure else "") + \
    ("-planned" if a.planned else "") + (f"-drop{a.drop:g}" if a.drop else "")
sim_dir = os.path.join(a.work, tag + "-sim")
dist_dir = os.path.join(a.work, tag + "-dist")
sets = ["--set", f"time.horizon={a.horizon}"] if a.horizon else []
if a.planned:
    os.makedirs(a.work, exist_ok=True)
    plan = os.path.join(a.work, tag + "-plan.json")
    with open(plan, "w") as f:
        json.dump({"agents": [{"id": i, "transient_plan": True} for i in range(1, a.planned + 1)]}, f)
    sets += ["--set", f"critic.initial_from={plan}", "--set", "learning.excitation={kind: none}"]
run_sim(a, a.scenario, sim_dir, ["--scale", a.scale] + sets)
run_id = new_run_id()
netns, prefix = f"kairos-lossy-{run_id % 0xFFFFFF:06x}", []


def ip(*argv):
    r = subprocess.run(argv, capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        fail(f"{' '.join(argv)}: {r.stderr.strip()}")
    return r.stdout


def dropped():
    """Datagrams the namespace's firewall dropped so far."""
    rows = ip("ip", "netns", "exec", netns, "iptables", "-L", "INPUT", "-v", "-n", "-x").splitlines()
    return sum(int(r.split()[0]) for r in rows if "DROP" in r)


try:
    if a.drop:
        ip("ip", "netns", "add", netns)
        ip("ip", "netns", "exec", netns, "ip", "link", "set", "lo", "up")
        ip("ip", "netns", "exec", netns, "iptables", "-A", "INPUT", "-i", "lo", "-p", "udp", "-m", "statistic",
           "--mode", "random", "--probability", str(a.drop), "-j", "DROP")
        prefix = ["ip", "netns", "exec", netns]
    with Launch(a, a.scenario, dist_dir, run_id,
                ["--scale", a.scale, "--transport", a.transport] + (["--secure"] if a.secure else []) + sets,
                prefix=prefix) as l:
        code, out = l.wait(timeout=240)
    lost = dropped() if a.drop else 0
finally:
    if a.drop:
        subprocess.run(["ip", "netns", "delete", netns], capture_output=True, timeout=30)
print(out)
if a.drop and lost == 0:
    fail("the namespace's firewall dropped no datagram: the run was not lossy")
if code != 0:
    fail(f"kairos-launch exited {code}")
assert_no_leftovers(run_id)
s = summary(dist_dir)
procs = s["processes"]
n = len(summary(sim_dir)["agents"])
expected = n + 2 + (1 if any(p["name"] == "kairos-attacker" for p in procs) else 0)
if len(procs) != expected or not all(p["ok"] for p in procs):
    fail(f"processes: {procs}")
if any(p["name"] == "kairos-attacker" for p in procs) and len(procs) != n + 3:
    fail("expected N + 3 processes")
diff = compare_telemetry(os.path.join(sim_dir, "telemetry.csv"), os.path.join(dist_dir, "telemetry.csv"))
if diff:
    fail("telemetry differs from kairos-sim: " + diff)
if (s.get("security", "off") != "off") != a.secure:
    fail(f"summary security: {s.get('security')}, expected {'on' if a.secure else 'off'}")
if s["mode"] != "lockstep" or not s.get("completed"):
    fail("summary: mode/completed wrong")
for key in ("entry_time_s", "deadline_met", "max_abs_u", "formation_error_final"):
    if s[key] != summary(sim_dir)[key]:
        fail(f"summary {key}: {s[key]} vs {summary(sim_dir)[key]}")
if a.planned:
    for da, sa in zip(s["agents"], summary(sim_dir)["agents"]):
        if da.get("transient") != sa.get("transient") or da["transient"]["planned_slope"] is None:
            fail(f"agent {da['id']}: transient {da.get('transient')} vs kairos-sim's {sa.get('transient')}")
print(f"OK: {tag}: {len(procs)} processes, telemetry identical to kairos-sim, {s['steps_per_second']:.0f} steps/s, "
      f"first step {s['launch_to_first_step_s']:.3f} s after launch" +
      (f", {lost} datagrams dropped, {s['messages']['step_repeats']} step repeats" if a.drop else ""))
