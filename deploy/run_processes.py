"""The processes of one Kairos run, found by their command line's `--run-id`
(every process kairos-launch starts carries it), for the scripts that watch
or kill them: the integration tests (tests/integration/kairos_it.py), the
benchmarks (bench/run.py) and the soak (deploy/soak.py)."""
import os


def run_processes(run_id):
    """{pid: argv} of the processes started for `run_id` (kairos-launch too)."""
    out = {}
    want = str(run_id)
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:  # a process that has just exited has no (or an empty) command line
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                argv = [x.decode(errors="replace") for x in f.read().split(b"\0") if x]
        except OSError:
            continue
        if "--run-id" in argv[:-1] and argv[argv.index("--run-id") + 1] == want:
            out[int(pid)] = argv
    return out


def process_name(argv):
    """kairos-plant, kairos-agent-2, kairos-echo-ping, ...: the executable,
    then its --id and its --role when it has them."""
    name = os.path.basename(argv[0])
    for flag in ("--id", "--role"):
        if flag in argv[:-1]:
            name += "-" + argv[argv.index(flag) + 1]
    return name


def rss_kb(pid):
    """The resident set of `pid` in kB (VmRSS), None when it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None
