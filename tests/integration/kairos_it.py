"""Helpers for Kairos's integration tests: real processes on this host, each
test with a time limit, every process it started cleaned up by PID, and a
check that nothing of its run is left behind."""
import argparse
import csv
import json
import os
import random
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "deploy"))
from run_processes import process_name, run_processes as run_processes_of  # noqa: E402


def args(extra=None):
    p = argparse.ArgumentParser()
    p.add_argument("--bin", required=True, help="directory of the kairos-* executables")
    p.add_argument("--scenarios", required=True, help="deploy/scenarios")
    p.add_argument("--work", required=True, help="scratch directory for run directories")
    p.add_argument("--domain", type=int, default=0)
    if extra:
        extra(p)
    a = p.parse_args()
    os.makedirs(a.work, exist_ok=True)
    return a


def fail(message):
    print("FAIL: " + message, flush=True)
    sys.exit(1)


def bin_dir_replacing(a, directory, exe, script):
    """A --bin-dir for kairos-launch: every kairos-* of a.bin linked into
    `directory`, except `exe`, which is the shell script `script`."""
    os.makedirs(directory, exist_ok=True)
    bin_dir = os.path.abspath(a.bin)
    for name in os.listdir(bin_dir):
        link = os.path.join(directory, name)
        if name.startswith("kairos-") and name != exe and not os.path.lexists(link):
            os.symlink(os.path.join(bin_dir, name), link)
    with open(os.path.join(directory, exe), "w") as f:
        f.write(script)
    os.chmod(os.path.join(directory, exe), 0o755)
    return directory


def new_run_id():
    return random.randrange(1, 2**62)


def run_processes(run_id):
    """PIDs of kairos processes started for `run_id` (by their command line)."""
    return list(run_processes_of(run_id))


def kairos_commands(a, run_dir, common, processes):
    """(log path, argv) of each (name, extra args) of `processes`: a Kairos
    process with the `common` args, logging to run_dir/<name>[-<id>].log."""
    return [(os.path.join(run_dir, f"{name}{'-' + extra[1] if extra else ''}.log"), [os.path.join(a.bin, name), *common, *extra])
            for name, extra in processes]


def run_by_hand(commands, timeout, spacing=0.0):
    """Starts each (log path, argv) of `commands` in order, `spacing` s apart,
    as a user spreading a run over hosts would (no launcher), and waits up to
    `timeout` s for all of them; kills what is left, by PID, either way.
    Returns their exit codes; fails when the time runs out."""
    procs = []
    try:
        for path, argv in commands:
            with open(path, "w") as log:
                procs.append(subprocess.Popen(argv, stdout=log, stderr=log))
            time.sleep(spacing)
        deadline = time.time() + timeout
        return [p.wait(timeout=max(1, deadline - time.time())) for p in procs]
    except subprocess.TimeoutExpired:
        fail(f"the processes started by hand did not finish within {timeout} s: {[c[1][0] for c in commands]}")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()


def assert_no_leftovers(run_id, grace=5.0):
    end = time.time() + grace
    while time.time() < end:
        left = run_processes(run_id)
        if not left:
            return
        time.sleep(0.1)
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    fail(f"processes of run {run_id} left behind: {left}")


def datasharing_segments():
    """Fast DDS data-sharing segments in /dev/shm. Kairos turns data sharing
    off, so a run of its processes must not add any: a SIGKILLed holder of a
    segment's mutex would make its peers abort."""
    try:
        return {f for f in os.listdir("/dev/shm") if f.startswith("fast_datasharing_")}
    except OSError:
        return set()


def pid_named(run_id, name):
    """The pid of this run's process `name` (kairos-leader, kairos-agent-2, ...), or None."""
    for pid, argv in run_processes_of(run_id).items():
        if process_name(argv) == name:
            return pid
    return None


def agent_pid(run_id, i):
    """The pid of kairos-agent --id i of this run, or None."""
    return pid_named(run_id, f"kairos-agent-{i}")


def kill_agent_by_hand(run_id, out, i, wait, settle=3.0):
    """kill -9 of agent i once it has written its first checkpoint (within
    `wait` s) and `settle` s more have passed, as a user would."""
    deadline = time.time() + wait
    while time.time() < deadline and not os.path.exists(os.path.join(out, "checkpoints", f"agent-{i}.json")):
        time.sleep(0.1)
    time.sleep(settle)
    pid = agent_pid(run_id, i)
    if pid is None:
        fail(f"kairos-agent {i} is not running")
    os.kill(pid, signal.SIGKILL)


class Launch:
    """kairos-launch in the background, killed (with its children) on exit.
    PREFIX goes before it (e.g. ip netns exec NAME)."""

    def __init__(self, a, scenario, out, run_id, extra=(), prefix=()):
        self.run_id = run_id
        self.out = out
        cmd = [*prefix, os.path.join(a.bin, "kairos-launch"), "--scenario", os.path.join(a.scenarios, scenario),
               "--out", out, "--run-id", str(run_id), "--domain", str(a.domain), "--no-plots", *extra]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def wait(self, timeout):
        try:
            out, _ = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            fail(f"kairos-launch did not finish within {timeout} s")
        return self.proc.returncode, out

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        for pid in run_processes(self.run_id):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.kill()


def run_sim(a, scenario, out, extra=()):
    cmd = [os.path.join(a.bin, "kairos-sim"), "--scenario", os.path.join(a.scenarios, scenario), "--out", out,
           "--no-plots", "-q", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        fail(f"kairos-sim failed: {r.stdout}{r.stderr}")


def summary(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as f:
        return json.load(f)


def compare_telemetry(a_path, b_path):
    """Every value of two telemetry files, compared as text (shortest round-trip
    form, so equal text is equal doubles). Returns None or the first difference."""
    with open(a_path) as fa, open(b_path) as fb:
        ra, rb = list(csv.reader(fa)), list(csv.reader(fb))
    if ra[0] != rb[0]:
        return "headers differ"
    if len(ra) != len(rb):
        return f"{len(ra) - 1} rows vs {len(rb) - 1} rows"
    header = ra[0]
    for k, (x, y) in enumerate(zip(ra[1:], rb[1:])):
        for c, (u, v) in enumerate(zip(x, y)):
            if u != v:
                return f"row {k} (t = {x[0]}), column {header[c]}: {u} vs {v}"
    return None
