"""The communication graph is the set of subscriptions: DDS discovery data of
a running system shows each agent reading exactly its own state, its
neighbours' status and (when pinned) the leader, and the plant reading every
agent's command topic."""
import json
import os
import subprocess
import time

import yaml_free_graph
from kairos_it import Launch, args, assert_no_leftovers, fail, new_run_id


def extra(p):
    p.add_argument("--scenario", required=True)


a = args(extra)
adjacency, pinning = yaml_free_graph.graph_of(os.path.join(a.scenarios, a.scenario))
n = len(pinning)
run_id = new_run_id()
out = os.path.join(a.work, "discovery-" + os.path.splitext(a.scenario)[0])
with Launch(a, a.scenario, out, run_id, ["--set", "time.horizon=30"]) as l:
    time.sleep(1.0)
    r = subprocess.run([os.path.join(a.bin, "kairos-echo"), "--graph", "--run-id", str(run_id), "--domain",
                        str(a.domain), "--duration", "2.5"], capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        fail("kairos-echo --graph: " + r.stderr)
    graph = json.loads(r.stdout)
    code, log = l.wait(timeout=120)
assert_no_leftovers(run_id)
if code != 0:
    fail(f"run failed: {log}")
print(json.dumps(graph, indent=1))
for i in range(1, n + 1):
    name = f"kairos-agent-{i}"
    if name not in graph:
        fail(f"{name} not discovered")
    expected = {f"kairos/plant/state/{i}"}
    expected |= {f"kairos/agent/{j + 1}/status" for j in range(n) if adjacency[i - 1][j] > 0}
    if pinning[i - 1] > 0:
        expected.add("kairos/leader/state")
    got = set(graph[name]["readers"])
    if got != expected:
        fail(f"{name} reads {sorted(got)}, expected exactly {sorted(expected)}")
    writers = set(graph[name]["writers"])
    if not {f"kairos/agent/{i}/status", f"kairos/agent/{i}/cmd"} <= writers:
        fail(f"{name} writes {sorted(writers)}")
    # Every topic it reads has a writer in the run.
    for t in expected:
        if not any(t in node["writers"] for node in graph.values()):
            fail(f"{name} reads {t}, which nobody writes")
plant = set(graph["kairos-plant"]["readers"])
missing = {f"kairos/agent/{i}/cmd" for i in range(1, n + 1)} - plant
if missing:
    fail(f"the plant does not read {sorted(missing)}")
print(f"OK: {n} agents, subscriptions equal the graph")
