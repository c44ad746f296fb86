"""Real time under CPU load: a 100 Hz run (paper-baseline by default) beside
`stress-ng --cpu N` (started and stopped by this script, by PID), with a
kill -9 of agent 3 by hand and --restart-crashed. With --priority P every
process runs under SCHED_FIFO (kairos-launch --realtime-priority P). Asserts
the guarantee, not a speed: the run completes, the agent is restarted, and
the deadline is met (||chi|| stays within the radius from the entry time on,
entry <= T_p). Prints the stale-command and latency figures.

    test_realtime_load.py --bin B --scenarios S --work W [--priority 50]
        [--hogs 2] [--horizon 20] [--scenario paper-learned.yaml] [--no-load] [--json OUT]
"""
import json
import os
import shutil
import signal
import subprocess

from kairos_it import Launch, args, assert_no_leftovers, fail, kill_agent_by_hand, new_run_id, summary


def extra(p):
    p.add_argument("--priority", type=int, default=0, help="kairos-launch --realtime-priority (0: normal scheduling)")
    p.add_argument("--hogs", type=int, default=2, help="stress-ng --cpu workers")
    p.add_argument("--horizon", type=float, default=20.0)
    p.add_argument("--scenario", default="paper-baseline.yaml")
    p.add_argument("--no-load", action="store_true", help="no stress-ng (the reference)")
    p.add_argument("--json", help="append the figures to this file (one JSON object a line)")


a = args(extra)


hog = None
if not a.no_load:
    stress = shutil.which("stress-ng")
    if not stress:
        fail("stress-ng is not installed (deploy/setup.sh installs it)")
    hog = subprocess.Popen([stress, "--cpu", str(a.hogs), "--timeout", f"{int(a.horizon + 60)}s", "--quiet"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
try:
    run_id = new_run_id()
    out = os.path.join(a.work, f"realtime-load-p{a.priority}")
    opts = ["--mode", "realtime", "--restart-crashed", "--set", f"time.horizon={a.horizon:g}"]
    if a.priority:
        opts += ["--realtime-priority", str(a.priority)]
    with Launch(a, a.scenario, out, run_id, opts) as l:
        kill_agent_by_hand(run_id, out, 3, wait=60)
        code, log = l.wait(timeout=a.horizon + 120)
finally:
    if hog is not None:
        hog.send_signal(signal.SIGINT)
        try:
            hog.wait(timeout=10)
        except subprocess.TimeoutExpired:
            hog.kill()
            hog.wait()
print(log)
assert_no_leftovers(run_id)
if code != 0:
    fail("the run did not complete under load after the crash and restart")
s = summary(out)
rt = s["realtime"]
crashes = [e for e in s.get("process_faults", []) if e.get("event") == "crashed" and e["process"] == "kairos-agent-3"]
figures = {"scenario": a.scenario, "load": not a.no_load, "hogs": a.hogs, "priority": a.priority, "deadline_met": s["deadline_met"],
           "entry_time_s": s["entry_time_s"], "stale_command_steps": rt["stale_command_steps"],
           "follower_steps": 4 * (s["steps"] + 1), "latency_ms": rt["command_latency_ms"], "overrun_steps": rt["overrun_steps"],
           "command_age_max": rt["command_age_steps"]["max"], "restarted": bool(crashes and crashes[0].get("restarted_at_step") is not None)}
print(json.dumps(figures))
if a.json:
    with open(a.json, "a") as f:
        f.write(json.dumps(figures) + "\n")
if not figures["restarted"]:
    fail(f"the launcher did not restart agent 3: {s.get('process_faults')}")
if rt.get("realtime_priority", 0) != (min(99, a.priority + 1) if a.priority else 0):  # the plant runs one above
    fail(f"the run's priority is {rt.get('realtime_priority')}, expected {a.priority}")
if not s["deadline_met"]:
    fail(f"the guarantee did not hold under load: {s['verdict']}")
print(f"OK: under {'no load' if a.no_load else f'stress-ng --cpu {a.hogs}'}, priority {a.priority}: {s['verdict']}; "
      f"stale {rt['stale_command_steps']} of {figures['follower_steps']} follower-steps, latency p99 "
      f"{rt['command_latency_ms']['p99']:.2f} ms, {rt['overrun_steps']} overruns")
