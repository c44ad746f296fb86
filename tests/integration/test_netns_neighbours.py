"""Namespace mode and the kernel's one IPv4 neighbour table (tools/netns.hpp).

Every network namespace on a host shares one ARP table, limited by
net.ipv4.neigh.default.gc_thresh3. With 32 followers (35 namespaces) the
default 1024 was too small: the kernel refused entries ("neighbor table
overflow"), and pairs of processes never discovered each other. This test
makes the same shortage small: it sets the limit just above what the host
uses now, runs 8 followers (11 namespaces, about 150 entries) across
namespaces with multicast discovery, and asserts that the launcher raised
the limit, said so, and the run completed. The limits are restored after.
Needs root; runs alone with the other namespace tests (RESOURCE_LOCK).
"""
import os
import subprocess
import sys

from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id, summary

SYSCTL = "/proc/sys/net/ipv4/neigh/default/"
a = args()


def read(name):
    with open(SYSCTL + name) as f:
        return int(f.read())


def write(name, value):
    with open(SYSCTL + name, "w") as f:
        f.write(f"{value}\n")


def entries_now():
    with open("/proc/net/stat/arp_cache") as f:
        f.readline()
        return int(f.readline().split()[0], 16)


here = os.path.dirname(os.path.abspath(__file__))
scenario = os.path.join(a.work, "neighbours-random8.yaml")
subprocess.run([sys.executable, os.path.join(here, "..", "..", "bench", "make_scenario.py"), "8", "random", scenario,
                "--horizon", "100"], check=True, timeout=60, stdout=subprocess.DEVNULL)

saved = {n: read(n) for n in ("gc_thresh2", "gc_thresh3")}
try:
    in_use = entries_now()
    low = in_use + 40  # room for the host, not for 11 namespaces (~154 entries)
    write("gc_thresh3", low)
    write("gc_thresh2", min(saved["gc_thresh2"], low))
    run_id = new_run_id()
    out = os.path.join(a.work, "netns-neighbours")
    with Launch(a, scenario, out, run_id, ["--isolation", "netns", "--set", "time.horizon=2", "--startup-timeout", "30"]) as l:
        code, log = l.wait(timeout=240)
    assert_no_leftovers(run_id)
    if "raised the kernel's IPv4 neighbour table limits for 11 namespaces" not in log:
        fail(f"the launcher did not say it raised the neighbour table limit (set to {low}):\n{log}")
    after = read("gc_thresh3")
    if after < 2 * (in_use + 11 * 15):
        fail(f"gc_thresh3 is {after} after the run, below twice the ~{in_use + 11 * 15} entries it needs")
    if code != 0:
        fail(f"11 namespaces with the raised limit did not complete:\n{log}")
    s = summary(out)
    # kairos-launch --make-neighbour-room (what deploy/containers.py calls for its containers): raises, then has room.
    write("gc_thresh3", low)
    write("gc_thresh2", min(saved["gc_thresh2"], low))
    launcher = os.path.join(a.bin, "kairos-launch")
    r = subprocess.run([launcher, "--make-neighbour-room", "40"], capture_output=True, text=True, timeout=30)
    needed = 40 * 43 + 40
    if r.returncode != 0 or "for 40 namespaces or containers" not in r.stderr or read("gc_thresh3") < 2 * needed:
        fail(f"--make-neighbour-room 40 with gc_thresh3 {low}: exit {r.returncode}, gc_thresh3 {read('gc_thresh3')} "
             f"(needs >= {2 * needed}): {r.stdout}{r.stderr}")
    raised = read("gc_thresh3")
    r = subprocess.run([launcher, "--make-neighbour-room", "40"], capture_output=True, text=True, timeout=30)
    if r.returncode != 0 or "has room for 40" not in r.stdout or read("gc_thresh3") != raised:
        fail(f"--make-neighbour-room 40 again: exit {r.returncode}, gc_thresh3 {raised} -> {read('gc_thresh3')}: "
             f"{r.stdout}{r.stderr}")
    print(f"OK: gc_thresh3 {low} -> {after}; 11 namespaces, multicast, launch to first step "
          f"{s.get('launch_to_first_step_s', 0):.2f} s, {s['steps_per_second']:.0f} steps/s; "
          f"--make-neighbour-room 40 raised {low} -> {raised}, then left it")
finally:
    write("gc_thresh3", saved["gc_thresh3"])
    write("gc_thresh2", saved["gc_thresh2"])
