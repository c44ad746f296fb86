"""kairos-launch --emit compose|k8s: the generated deployment files, checked
structurally (no Docker engine or cluster on these machines): they parse,
every process of the scenario is there exactly once with a consistent
command line, names are valid, the scenario they carry loads and runs, and
the DDS profile points at the Discovery Server where one is used."""
import os
import re
import subprocess

import yaml

from kairos_it import args, fail

a = args()
DNS1123 = re.compile(r"^[a-z0-9]([-a-z0-9]*[a-z0-9])?$")


def launch(*extra):
    r = subprocess.run([os.path.join(a.bin, "kairos-launch"), *extra], capture_output=True, text=True, timeout=60)
    if r.returncode != 0:
        fail(f"kairos-launch {' '.join(extra)} failed: {r.stdout}{r.stderr}")
    return r.stdout


def loads(path):
    r = subprocess.run([os.path.join(a.bin, "kairos-sim"), "--scenario", path, "--out", os.path.join(a.work, "emit-sim"),
                        "--set", "time.horizon=0.1", "-q", "--no-plots"], capture_output=True, text=True, timeout=60)
    if r.returncode != 0:
        fail(f"the emitted scenario does not run: {r.stderr}")


def expected(followers, attacker=True):
    return {"plant", "leader", *(["attacker"] if attacker else []), *[f"agent-{i}" for i in range(1, followers + 1)]}


def check_command(cmd, name, run_id):
    if not cmd[0].startswith("kairos-"):
        fail(f"{name}: command {cmd[0]} is not a Kairos process")
    want = {"--scenario": "/kairos/scenario/scenario.yaml", "--run-id": str(run_id), "--transport": "/kairos/dds/kairos.xml"}
    for k, v in want.items():
        if k not in cmd or cmd[cmd.index(k) + 1] != v:
            fail(f"{name}: {k} is not {v}: {cmd}")
    if name.startswith("agent-") and cmd[cmd.index("--id") + 1] != name.split("-")[1]:
        fail(f"{name}: wrong --id in {cmd}")


for scenario, followers in [("paper.yaml", 4), ("directed-ring5.yaml", 5)]:
    for discovery in ["multicast", "server"]:
        out = os.path.join(a.work, f"emit-compose-{scenario}-{discovery}")
        launch("--scenario", os.path.join(a.scenarios, scenario), "--out", out, "--emit", "compose", "--run-id", "77",
               "--discovery", discovery)
        with open(os.path.join(out, "compose.yaml")) as f:
            c = yaml.safe_load(f)
        services = set(c["services"])
        want = expected(followers) | ({"kairos-discovery"} if discovery == "server" else set())
        if services != want:
            fail(f"compose services {sorted(services)} != {sorted(want)}")
        for name, svc in c["services"].items():
            if not DNS1123.match(name):
                fail(f"service name {name} is not DNS-1123")
            if name == "kairos-discovery":
                continue
            check_command(svc["command"], name, 77)
            if "./scenario:/kairos/scenario:ro" not in svc["volumes"] or "./runs:/runs" not in svc["volumes"]:
                fail(f"{name}: volumes {svc['volumes']}")
            if any("security" in v for v in svc["volumes"]):
                fail(f"{name}: a security volume in a run without security")
            if svc.get("restart") != ("on-failure" if name.startswith("agent-") else "no"):
                fail(f"{name}: restart policy {svc.get('restart')!r}")
            if discovery == "server" and svc.get("depends_on") != ["kairos-discovery"]:
                fail(f"{name} does not wait for the Discovery Server")
        if os.stat(os.path.join(out, "runs")).st_mode & 0o777 != 0o777:
            fail("compose: runs/ is not writable by the image's user (uid 10001)")
        if discovery == "server" and c["services"]["kairos-discovery"]["command"][0] != "/bin/sh":
            fail("compose: the Discovery Server is not behind the shell that stops it on SIGTERM")
        loads(os.path.join(out, "scenario", "scenario.yaml"))
        xml = open(os.path.join(out, "dds", "kairos.xml")).read()
        if (discovery == "server") != ("<address>kairos-discovery</address>" in xml) or "useBuiltinTransports>false" not in xml:
            fail(f"the compose profile does not match discovery = {discovery}")
    out = os.path.join(a.work, f"emit-k8s-{scenario}")
    launch("--scenario", os.path.join(a.scenarios, scenario), "--out", out, "--emit", "k8s", "--run-id", "78")
    with open(os.path.join(out, "kairos.yaml")) as f:
        docs = [d for d in yaml.safe_load_all(f) if d]
    kinds = [(d["kind"], d["metadata"]["name"]) for d in docs]
    for need in [("ConfigMap", "kairos-scenario-78"), ("PersistentVolumeClaim", "kairos-runs-78"), ("Pod", "kairos-discovery"),
                 ("Service", "kairos-discovery")]:
        if need not in kinds:
            fail(f"k8s: no {need} in {kinds}")
    if any(k == "Secret" for k, _ in kinds):
        fail("k8s: a Secret in a run without security (podman kube play cannot mount an empty one)")
    pods = {d["metadata"]["name"]: d for d in docs if d["kind"] == "Pod"}
    if set(pods) != {"kairos-" + p for p in expected(followers)} | {"kairos-discovery"}:
        fail(f"k8s pods {sorted(pods)}")
    server = pods.pop("kairos-discovery")
    if server["metadata"]["labels"]["kairos/process"] != "discovery" or server["spec"]["containers"][0]["command"][0] != "/bin/sh":
        fail("k8s: the Discovery Server pod (selected by its Service, run behind a shell that stops it on SIGTERM)")
    for name, pod in pods.items():
        if not DNS1123.match(name):
            fail(f"pod name {name} is not DNS-1123")
        ctr = pod["spec"]["containers"][0]
        check_command(ctr["command"], ctr["name"], 78)
        if pod["metadata"]["labels"]["kairos/run"] != "78":
            fail(f"{name}: run label")
        mounts = {m["name"] for m in ctr["volumeMounts"]}
        vols = {v["name"] for v in pod["spec"]["volumes"]}
        if mounts != vols or vols != {"scenario", "dds", "runs"}:
            fail(f"{name}: mounts {mounts} vs volumes {vols}")
        runs = next(v for v in pod["spec"]["volumes"] if v["name"] == "runs")
        if runs.get("persistentVolumeClaim", {}).get("claimName") != "kairos-runs-78":
            fail(f"{name}: the run directory is not the claim kairos-runs-78: {runs}")
        if pod["spec"]["securityContext"].get("runAsUser") != 10001:
            fail(f"{name}: not run as the image's user")
    svc = next(d for d in docs if d["kind"] == "Service")
    if svc["spec"]["ports"][0]["protocol"] != "UDP" or svc["spec"]["selector"]["kairos/process"] != "discovery":
        fail("k8s: the Discovery Server Service")
    cm = next(d for d in docs if d["kind"] == "ConfigMap")
    path = os.path.join(out, "scenario-from-configmap.yaml")
    with open(path, "w") as f:
        f.write(cm["data"]["scenario.yaml"])
    loads(path)
    if "<address>kairos-discovery</address>" not in cm["data"]["kairos.xml"]:
        fail("k8s: the participants are not clients of the Discovery Server Service")
    print(f"OK: {scenario}: compose (multicast and server) and k8s ({len(docs)} objects, {len(pods)} pods) are consistent")

# DDS-Security in containers: compose with multicast carries the artifacts and every service uses them;
# the combinations that need the (identity-less) Discovery Server are refused with a reason.
out = os.path.join(a.work, "emit-compose-secure")
launch("--scenario", os.path.join(a.scenarios, "paper.yaml"), "--out", out, "--emit", "compose", "--run-id", "79", "--secure")
with open(os.path.join(out, "compose.yaml")) as f:
    c = yaml.safe_load(f)
for name, svc in c["services"].items():
    cmd = svc["command"]
    if "--security" not in cmd or cmd[cmd.index("--security") + 1] != "/kairos/security":
        fail(f"secure compose: {name} does not use the artifacts: {cmd}")
    if not os.path.isfile(os.path.join(out, "security", name, "cert.pem")):
        fail(f"secure compose: no identity for {name}")
    if "./security:/kairos/security:ro" not in svc["volumes"]:
        fail(f"secure compose: {name} does not mount the artifacts")
if os.geteuid() == 0:
    for root, _, files in os.walk(os.path.join(out, "security")):
        for f in files:
            if os.stat(os.path.join(root, f)).st_uid != 10001:
                fail(f"secure compose: {os.path.join(root, f)} is not the image user's (uid 10001) to read")
for extra in (["--emit", "k8s"], ["--emit", "compose", "--discovery", "server"]):
    r = subprocess.run([os.path.join(a.bin, "kairos-launch"), "--scenario", os.path.join(a.scenarios, "paper.yaml"),
                        "--out", os.path.join(a.work, "emit-refused"), "--secure", *extra], capture_output=True, text=True, timeout=60)
    if r.returncode != 2 or "not supported" not in r.stderr:
        fail(f"--secure {' '.join(extra)}: exit {r.returncode}: {r.stderr}")
print("OK: secure compose uses an identity per service; secure k8s / Discovery Server refused with a reason")
