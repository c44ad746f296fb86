#!/usr/bin/python3
"""Runs one Kairos deployment in containers with podman, as emitted by
`kairos-launch --emit`, and collects its results (`deploy/containers.sh run`);
`test` also says whether its telemetry equals kairos-sim's, and by default
runs both paths, one after the other (OUT/compose, OUT/kube-play):

  compose   podman-compose -p NAME up -d of compose.yaml (multicast, or
            --discovery server, or --secure with multicast)
  k8s       podman kube play --network NAME of kairos.yaml (the Discovery
            Server; the run directory in the claim's named volume)

The results go to OUT: deployment/ (the emitted files), run/ (telemetry.csv,
summary.json, checkpoints), logs/<container>.log, sim/ (test: kairos-sim in
the same image on the same resolved scenario) and result.json (launch to
first step, steps/s, wall time, telemetry equal or not). Whatever happens,
no container, pod, volume or network of the run is left (`cleanup`).
"""
import argparse
import glob
import json
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def log(msg):
    print(f"containers: {msg}", file=sys.stderr, flush=True)


def sh(*cmd, timeout=120, check=True, quiet=False):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {(r.stderr or r.stdout).strip()[-2000:]}")
    return r


def parse(argv):
    p = argparse.ArgumentParser(prog="deploy/containers.sh run|test", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=["run", "test"])
    p.add_argument("--scenario", default=os.path.join(ROOT, "deploy", "scenarios", "paper-baseline.yaml"))
    p.add_argument("--scale", type=float, default=1.0)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override (repeatable)")
    p.add_argument("--discovery", choices=["multicast", "server"], default="multicast")
    p.add_argument("--secure", action="store_true", help="DDS-Security (compose with multicast only)")
    p.add_argument("--path", choices=["compose", "k8s", "both"],
                   help="compose (podman-compose), k8s (podman kube play of the Kubernetes manifest), or both, one after "
                        "the other, in OUT/compose and OUT/kube-play (default: compose for run, both for test; both "
                        "means compose alone with --secure or --discovery server, which kube play does not take)")
    p.add_argument("--k8s", action="store_const", const="k8s", dest="path", help="the same as --path k8s")
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "containers"))
    p.add_argument("--image", default="kairos:latest")
    p.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"), help="where kairos-launch is (to emit the files)")
    p.add_argument("--run-id", type=int, default=0, help="default: random")
    p.add_argument("--timeout", type=float, default=600, help="seconds for the whole run")
    p.add_argument("--kill-agent", type=int, default=0, metavar="I",
                   help="fault: SIGKILL agent I's process once it has written a checkpoint (a crash); its container "
                        "restarts on failure and the agent resumes from its checkpoint")
    p.add_argument("--startup-attempts", type=int, default=0, metavar="N",
                   help="start the whole deployment again (new run id) when the plant gave up waiting for its peers at "
                        "startup, up to N attempts, each counted in result.json (default: 3 with --secure, where Fast DDS 2.9 "
                        "sometimes leaves a pair of participants unmatched for good, docs/security.md; else 1)")
    a = p.parse_args(argv)
    if a.startup_attempts < 0:
        p.error("--startup-attempts must be >= 1")
    a.startup_attempts = a.startup_attempts or (3 if a.secure else 1)
    a.path = a.path or ("both" if a.command == "test" else "compose")
    a.k8s = a.path == "k8s"
    if a.secure and (a.k8s or a.discovery == "server"):
        p.error("--secure needs compose with multicast discovery (the Discovery Server has no identity; docs/security.md)")
    if not os.path.isfile(a.scenario):
        p.error(f"no scenario file {a.scenario}")
    if sh("podman", "image", "exists", a.image, check=False).returncode != 0:
        p.error(f"no image {a.image}: run bash deploy/containers.sh build [--fast] first")
    if not a.run_id:
        a.run_id = int.from_bytes(os.urandom(4), "little") | 1
    return a


class Deployment:
    """One emitted deployment under podman; `cleanup` removes all of it."""

    def __init__(self, a):
        self.a = a
        self.tag = str(a.run_id % 100000)
        self.project = f"kairos-{self.tag}"  # the compose project (podman-compose 1.0.3 ignores the file's name:)
        self.network = f"kairos-{self.tag}-net"
        self.dir = os.path.join(a.out, "deployment")
        self.containers = []

    def emit(self):
        kind = "k8s" if self.a.k8s else "compose"
        cmd = [os.path.join(self.a.bin, "kairos-launch"), "--scenario", self.a.scenario, "--out", self.dir, "--emit", kind,
               "--run-id", str(self.a.run_id), "--scale", repr(self.a.scale), "--image", self.a.image]
        for s in self.a.set:
            cmd += ["--set", s]
        if not self.a.k8s:
            cmd += ["--discovery", self.a.discovery]
        if self.a.secure:
            cmd.append("--secure")
        sh(*cmd)

    def container_count(self):
        """Containers the emitted files start: compose services, or kube play Pods."""
        import yaml
        if self.a.k8s:
            with open(os.path.join(self.dir, "kairos.yaml")) as f:
                return sum(1 for d in yaml.safe_load_all(f) if d and d.get("kind") == "Pod")
        with open(os.path.join(self.dir, "compose.yaml")) as f:
            return len(yaml.safe_load(f)["services"])

    def make_neighbour_room(self):
        """Every container is a network namespace, and the kernel's IPv4 neighbour table is shared by all
        of them: past its limit, pairs of containers never reach each other (docs/deploy.md). kairos-launch
        raises the limit when it is too small for these containers (root), or says what to set by hand."""
        n = self.container_count()
        r = sh(os.path.join(self.a.bin, "kairos-launch"), "--make-neighbour-room", str(n), check=False)
        for line in (r.stdout + r.stderr).strip().splitlines():
            log(line)
        if r.returncode != 0 and n > 25:
            raise RuntimeError(f"{n} containers may overflow the kernel's neighbour table, which could not be raised")

    def up(self):
        self.make_neighbour_room()
        if self.a.k8s:
            sh("podman", "network", "create", self.network)
            sh("podman", "kube", "play", "--network", self.network, os.path.join(self.dir, "kairos.yaml"), timeout=600)
            names = sh("podman", "ps", "-a", "--filter", f"label=kairos/run={self.a.run_id}", "--format",
                       "{{.Names}}").stdout.split()
            self.containers = [n for n in names if not n.endswith("-infra")]
            self.plant = "kairos-plant-plant"
        else:
            sh("podman-compose", "-p", self.project, "-f", os.path.join(self.dir, "compose.yaml"), "up", "-d", timeout=900)
            self.containers = sh("podman", "ps", "-a", "--filter", f"label=io.podman.compose.project={self.project}",
                                 "--format", "{{.Names}}").stdout.split()
            self.plant = f"{self.project}_plant_1"
        if self.plant not in self.containers:
            raise RuntimeError(f"no plant container among {self.containers}")
        self.check_started()

    def check_started(self):
        """podman-compose up -d exits 0 when containers failed to start (a network that could not be set
        up, say), and podman wait then reports 0 for a container that never ran: refuse that here."""
        r = sh("podman", "inspect", "--format", "{{.Name}}\t{{.State.Status}}\t{{.State.Error}}", *self.containers, check=False)
        never = [line.split("\t") for line in r.stdout.splitlines() if line.split("\t")[1:2] == ["created"]]
        if r.returncode != 0 or never:
            why = "; ".join(f"{n[0]}: {n[2] if len(n) > 2 and n[2] else 'never started'}" for n in never)
            raise RuntimeError(f"containers that did not start: {why or r.stderr.strip()}")

    def agent(self, i):
        return f"kairos-agent-{i}-agent-{i}" if self.a.k8s else f"{self.project}_agent-{i}_1"

    def run_dir(self):
        if not self.a.k8s:
            return os.path.join(self.dir, "runs", "run")
        volume = f"kairos-runs-{self.tag}"
        return os.path.join(sh("podman", "volume", "inspect", volume, "--format", "{{.Mountpoint}}").stdout.strip(), "run")

    def wait_plant(self, deadline):
        r = sh("podman", "wait", self.plant, timeout=max(1.0, deadline - time.time()), check=False)
        return int(r.stdout.strip() or -1)

    def save_logs(self, to):
        os.makedirs(to, exist_ok=True)
        for c in self.containers:
            r = sh("podman", "logs", c, check=False)
            with open(os.path.join(to, c + ".log"), "w") as f:
                f.write(r.stdout + r.stderr)

    def cleanup(self):
        """Every container, pod, volume and network of this run, whether it passed or not."""
        if self.a.k8s:
            sh("podman", "kube", "down", os.path.join(self.dir, "kairos.yaml"), check=False, timeout=120)
            for volume in (f"kairos-runs-{self.tag}", f"kairos-scenario-{self.tag}"):  # the claim's and the ConfigMap's
                sh("podman", "volume", "rm", "-f", volume, check=False)
        else:
            sh("podman-compose", "-p", self.project, "-f", os.path.join(self.dir, "compose.yaml"), "down", check=False,
               timeout=300)
        for label in (f"kairos/run={self.a.run_id}", f"io.podman.compose.project={self.project}"):
            left = sh("podman", "ps", "-aq", "--filter", f"label={label}", check=False).stdout.split()
            if left:
                sh("podman", "rm", "-f", *left, check=False)
        for net in (self.network, f"{self.project}_kairos"):
            sh("podman", "network", "rm", "-f", net, check=False)


def crash_agent_after_checkpoint(d, i, run_dir, deadline):
    """SIGKILL of agent i's process (a crash, as the engine sees it) once its
    checkpoint exists. Not `podman kill`: the engine takes that for a stop by
    the user, and neither podman nor Docker restarts such a container."""
    ck = os.path.join(run_dir, "checkpoints", f"agent-{i}.json")
    while not os.path.exists(ck):
        if time.time() > deadline:
            raise RuntimeError(f"agent {i} wrote no checkpoint ({ck})")
        time.sleep(0.05)
    pid = int(sh("podman", "inspect", "--format", "{{.State.Pid}}", d.agent(i)).stdout.strip())
    os.kill(pid, 9)
    log(f"fault: SIGKILL of {d.agent(i)}'s process (pid {pid} on this host)")


def sim_in_image(a, deployment_dir, out):
    """kairos-sim on the deployment's own resolved scenario, in the same image."""
    if a.k8s:
        import yaml  # the ConfigMap holds the scenario
        with open(os.path.join(deployment_dir, "kairos.yaml")) as f:
            cm = next(d for d in yaml.safe_load_all(f) if d and d["kind"] == "ConfigMap")
        os.makedirs(os.path.join(deployment_dir, "scenario"), exist_ok=True)
        with open(os.path.join(deployment_dir, "scenario", "scenario.yaml"), "w") as f:
            f.write(cm["data"]["scenario.yaml"])
    os.makedirs(out, exist_ok=True)
    os.chmod(out, 0o777)
    sh("podman", "run", "--rm", "-v", f"{os.path.join(deployment_dir, 'scenario')}:/kairos/scenario:ro", "-v", f"{out}:/out",
       a.image, "kairos-sim", "--scenario", "/kairos/scenario/scenario.yaml", "--scale", repr(a.scale), "--out", "/out/sim",
       "--no-plots", "-q", timeout=600)
    return os.path.join(out, "sim")


def deploy_once(a, out):
    """One deployment of `a` (compose, or kube play with a.k8s) with its
    results in `out`; (exit code, result)."""
    os.makedirs(out)
    a.out = out
    d = Deployment(a)
    path = "kube play" if a.k8s else f"compose ({a.discovery}{', secure' if a.secure else ''})"
    result = {"path": path, "run_id": a.run_id, "scenario": a.scenario, "scale": a.scale, "image": a.image}
    code = 1
    try:
        d.emit()
        started = time.time()
        deadline = started + a.timeout
        log(f"{path}: run {a.run_id}, starting the containers")
        d.up()
        result["containers"] = len(d.containers)
        result["up_s"] = round(time.time() - started, 2)
        if a.kill_agent:
            crash_agent_after_checkpoint(d, a.kill_agent, d.run_dir(), deadline)
        result["plant_exit"] = d.wait_plant(deadline)
        shutil.copytree(d.run_dir(), os.path.join(out, "run"))
        d.save_logs(os.path.join(out, "logs"))
        with open(os.path.join(out, "run", "summary.json")) as f:
            s = json.load(f)
        result.update(wall_s=round(time.time() - started, 2), verdict=s.get("verdict"), deadline_met=s.get("deadline_met"),
                      steps_per_second=s.get("steps_per_second"),
                      launch_to_first_step_s=round(s["first_step_unix_s"] - started, 2) if s.get("first_step_unix_s") else None)
        if a.kill_agent:
            result["killed_agent_resumed"] = s["agents"][a.kill_agent - 1]["bus"].get("resumed")
        code = 0 if result["plant_exit"] == 0 else 1
        if a.command == "test":
            sim = sim_in_image(a, d.dir, os.path.join(out, "sim-out"))
            with open(os.path.join(sim, "telemetry.csv"), "rb") as f1, open(os.path.join(out, "run", "telemetry.csv"), "rb") as f2:
                result["telemetry_equals_kairos_sim"] = f1.read() == f2.read()
            if not result["telemetry_equals_kairos_sim"]:
                code = 1
    except (RuntimeError, subprocess.TimeoutExpired, OSError, KeyError, ValueError) as e:
        result["error"] = str(e)
        log(f"error: {e}")
        try:
            d.save_logs(os.path.join(out, "logs"))
        except (RuntimeError, subprocess.TimeoutExpired, OSError):
            pass
    finally:
        d.cleanup()
    with open(os.path.join(out, "result.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result), flush=True)
    return code, result


def startup_failure(out):
    """The plant's own account when it gave up at startup (its log), else None."""
    for f in sorted(glob.glob(os.path.join(out, "logs", "*plant*.log"))):
        with open(f, errors="replace") as fh:
            for line in fh:
                if "startup: no answer within" in line:
                    return line.strip()
    return None


def deploy(a, out):
    """deploy_once, again from scratch while the plant gave up at startup and
    attempts are left; the failed attempts stay in OUT.attempt-K."""
    run_id = a.run_id
    failures = []
    for attempt in range(1, a.startup_attempts + 1):
        code, result = deploy_once(a, out)
        why = startup_failure(out) if result.get("plant_exit") == 4 else None
        if why is None or attempt == a.startup_attempts:
            break
        failures.append({"attempt": attempt, "run_id": a.run_id, "failure": why})
        log(f"startup attempt {attempt} of {a.startup_attempts} failed ({why}); starting the deployment again")
        kept = f"{out}.attempt-{attempt}"
        if os.path.exists(kept):
            shutil.rmtree(kept)
        os.rename(out, kept)
        a.run_id = int.from_bytes(os.urandom(4), "little") | 1
    a.run_id = run_id
    result["startup_attempts"] = len(failures) + 1
    result["startup_failures"] = failures
    with open(os.path.join(out, "result.json"), "w") as f:
        json.dump(result, f, indent=2)
    return code, result


def main(argv):
    a = parse(argv)
    top = a.out
    if os.path.exists(top):
        shutil.rmtree(top)
    if a.path != "both":
        return deploy(a, top)[0]
    os.makedirs(top)
    codes, results = [], []
    for k8s, sub in ((False, "compose"), (True, "kube-play")):
        if k8s and (a.secure or a.discovery == "server"):
            log("kube play skipped: it takes neither --secure nor --discovery (the manifest always uses the server)")
            continue
        a.k8s = k8s
        code, result = deploy(a, os.path.join(top, sub))
        codes.append(code)
        results.append(result)
    with open(os.path.join(top, "result.json"), "w") as f:
        json.dump({"paths": results}, f, indent=2)
    for r in results:
        equal = r.get("telemetry_equals_kairos_sim")
        log(f"{r['path']}: " + (f"error: {r['error']}" if "error" in r else
                                f"plant exit {r.get('plant_exit')}, {r.get('verdict')}" +
                                ("" if equal is None else f"; telemetry {'equals' if equal else 'DIFFERS from'} kairos-sim's")))
    return max(codes)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
