"""deploy/containers.py's counted startup retry, without podman: deploy_once
is replaced by a stand-in that fails at startup (plant exit 4, the plant's
log saying it gave up) a given number of times, then succeeds. The retry
must start again only on that failure, with a new run id each time, keep
the failed attempts, count them in result.json, and stop at the limit."""
import argparse
import importlib.util
import json
import os
import shutil
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("containers", os.path.join(HERE, "..", "..", "deploy", "containers.py"))
containers = importlib.util.module_from_spec(spec)
spec.loader.exec_module(containers)


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def stand_in(outcomes, seen):
    """deploy_once that plays `outcomes` (plant exit codes; 4 = gave up at startup) in order."""
    def deploy_once(a, out):
        code = outcomes[len(seen)]
        seen.append(a.run_id)
        os.makedirs(os.path.join(out, "logs"))
        with open(os.path.join(out, "logs", f"kairos-{a.run_id}_plant_1.log"), "w") as f:
            if code == 4:
                f.write("[kairos-plant] [error] startup: no answer within 88 s from kairos-agent-2 (writer of kairos/agent/2/cmd)\n")
            else:
                f.write("[kairos-plant] [info] finished\n")
        result = {"plant_exit": code, "run_id": a.run_id}
        with open(os.path.join(out, "result.json"), "w") as f:
            json.dump(result, f)
        return (0 if code == 0 else 1), result
    return deploy_once


work = tempfile.mkdtemp(prefix="kairos-retry-")
try:
    # Two startup failures, then a run: three attempts, two kept, three run ids.
    seen = []
    containers.deploy_once = stand_in([4, 4, 0], seen)
    a = argparse.Namespace(startup_attempts=3, run_id=11)
    out = os.path.join(work, "a")
    code, res = containers.deploy(a, out)
    if code != 0 or res["startup_attempts"] != 3 or len(res["startup_failures"]) != 2:
        fail(f"two failures then a run: code {code}, {res}")
    if len(set(seen)) != 3 or seen[0] != 11 or a.run_id != 11:
        fail(f"each attempt needs its own run id (and the caller's stays): {seen}, now {a.run_id}")
    if not all(os.path.isdir(f"{out}.attempt-{k}") for k in (1, 2)):
        fail("the failed attempts are not kept")
    with open(os.path.join(out, "result.json")) as f:
        if json.load(f)["startup_attempts"] != 3:
            fail("result.json does not count the attempts")
    # The limit: three failures with three attempts give up, failing.
    seen = []
    containers.deploy_once = stand_in([4, 4, 4, 0], seen)
    code, res = containers.deploy(argparse.Namespace(startup_attempts=3, run_id=12), os.path.join(work, "b"))
    if code == 0 or len(seen) != 3 or res["plant_exit"] != 4:
        fail(f"past the limit it must fail after 3 attempts: code {code}, {len(seen)} attempts, {res}")
    # Any other failure is not retried.
    seen = []
    containers.deploy_once = stand_in([1, 0], seen)
    code, res = containers.deploy(argparse.Namespace(startup_attempts=3, run_id=13), os.path.join(work, "c"))
    if code == 0 or len(seen) != 1 or res["startup_attempts"] != 1:
        fail(f"a failure other than at startup must not be retried: code {code}, {len(seen)} attempts")
    print("OK: startup failures are retried with new run ids up to the limit, kept and counted; other failures are not")
finally:
    shutil.rmtree(work, ignore_errors=True)
