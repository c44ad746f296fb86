#!/usr/bin/env python3
"""Kairos benchmark suite. Writes OUT/bench.json and OUT/bench.md.

    run.py --bin BUILD/bin --out DIR [--quick] [--long] [--skip PARTS]
           [--rounds N] [--cases paper,ring8,...]

  micro     Google Benchmark: one agent step (learning, replay stack of 80),
            one plant step, scenario load, 60 s kairos-sim runs
  floor     lockstep steps/s of Kairos against kairos-floor (same processes,
            topics, sizes and step pattern, no control code), measured back
            to back, for the paper scenario and 4/8/16/32 followers on ring
            and random graphs, shared memory and UDP
  realtime  command latency and age, missed steps at 100 Hz and 1 kHz
  memory    RSS of every process during the 100 Hz run, and its slope
            (--long: a 10-minute 100 Hz run)
  security  the cost of DDS-Security (PKI-DH, access control, AES-GCM) on the
            paper baseline: lockstep steps/s, 100 Hz command latency p50/p99,
            startup and RSS, off and on alternately in the same invocation

--quick runs each part briefly (to check that the suite works, e.g. in CI).
Figures are measured on a shared machine: read them as ratios within one run.
"""
import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "deploy"))
from run_processes import process_name, rss_kb, run_processes  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SCEN = os.path.join(HERE, "..", "deploy", "scenarios")


def sh(cmd, timeout, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    return r.stdout


def micro(a, out):
    path = os.path.join(out, "micro.json")
    cmd = [os.path.join(a.bin, "kairos-micro-bench"), f"--benchmark_out={path}", "--benchmark_out_format=json"]
    if a.quick:
        cmd += ["--benchmark_min_time=0.01", "--benchmark_filter=AgentStep|PlantStep|ScenarioLoad|Sim60s_Baseline"]
    sh(cmd, timeout=900)
    res = json.load(open(path))
    return {b["name"]: {"real_time": b["real_time"], "unit": b["time_unit"],
                        **{k: v for k, v in b.items() if k in ("replay_samples", "learning", "steps")}}
            for b in res["benchmarks"]}


def children_of_run(run_id):
    """{pid: name} of the run's processes (deploy/run_processes.py)."""
    return {pid: process_name(argv) for pid, argv in run_processes(run_id).items()}


def kill_run(run_id):
    for pid in children_of_run(run_id):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def launch(a, scenario, out, extra, timeout, sample_rss=False):
    run_id = random.randrange(1, 2**62)
    cmd = [os.path.join(a.bin, "kairos-launch"), "--scenario", scenario, "--out", out, "--run-id", str(run_id),
           "--domain", str(a.domain), "--no-plots", "-q", *extra]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    samples = {}
    t0 = time.time()
    try:
        while p.poll() is None:
            if sample_rss:
                for pid, name in children_of_run(run_id).items():
                    if "launch" in name:
                        continue
                    kb = rss_kb(pid)
                    if kb:
                        samples.setdefault(name, []).append((time.time() - t0, kb))
            if time.time() - t0 > timeout:
                raise RuntimeError(f"{scenario}: no result within {timeout} s")
            time.sleep(0.5 if sample_rss else 0.05)
        log = p.stdout.read()
        if p.returncode != 0:
            raise RuntimeError(f"kairos-launch exited {p.returncode}: {log[-2000:]}")
    finally:
        if p.poll() is None:
            p.kill()
        kill_run(run_id)
    return json.load(open(os.path.join(out, "summary.json"))), samples


def process_set(a, scenario):
    """(followers, has an attacker) of SCENARIO, from a 0.01 s kairos-sim run."""
    sh([os.path.join(a.bin, "kairos-sim"), "--scenario", scenario, "--out", os.path.join(a.out, "tmp-floor-sim"),
        "--no-plots", "-q", "--set", "time.horizon=0.01"], timeout=60)
    with open(os.path.join(a.out, "tmp-floor-sim", "summary.json")) as f:
        n = len(json.load(f)["agents"])
    with open(scenario) as f:
        return n, "attacks:" in f.read()


def plant_result(stdout, logs):
    """The JSON line kairos-floor's plant prints at its end: the last line
    that is one (its log lines, e.g. on leaving, go to stdout too)."""
    lines = [x for x in stdout.strip().splitlines() if x.startswith("{")]
    if not lines:
        raise RuntimeError(f"kairos-floor's plant printed no result (logs in {logs}): {stdout[-600:]}")
    return json.loads(lines[-1])


def floor(a, scenario, steps, transport, timeout, logs, extra=()):
    """Runs kairos-floor with the scenario's process set (EXTRA: more options for
    every process, e.g. --hops 2); returns the plant's JSON. Each process's
    stderr goes to LOGS/<role>.log."""
    n, has_attacker = process_set(a, scenario)
    run_id = random.randrange(1, 2**62)
    common = ["--scenario", scenario, "--run-id", str(run_id), "--domain", str(a.domain), "--transport", transport,
              "--steps", str(steps), "--run-dir", a.out, *extra]
    exe = os.path.join(a.bin, "kairos-floor")
    os.makedirs(logs, exist_ok=True)

    files = []

    def err(role):
        files.append(open(os.path.join(logs, "-".join(x for x in role if x not in ("--role", "--id")) + ".log"), "w"))
        return files[-1]
    procs = [subprocess.Popen([exe, "--role", "plant", *common], stdout=subprocess.PIPE, stderr=err(["plant"]), text=True)]
    roles = [["--role", "leader"]] + ([["--role", "attacker"]] if has_attacker else []) + \
            [["--role", "agent", "--id", str(i)] for i in range(1, n + 1)]
    for r in roles:
        procs.append(subprocess.Popen([exe, *r, *common], stdout=subprocess.DEVNULL, stderr=err(r)))
    try:
        out, _ = procs[0].communicate(timeout=timeout)
        for p in procs[1:]:
            p.wait(timeout=15)
    except subprocess.TimeoutExpired as e:
        raise RuntimeError(f"kairos-floor did not finish: {e} (stderr in {logs})") from e
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        kill_run(run_id)
        for f in files:
            f.close()
    bad = [(" ".join(r), p.returncode) for r, p in zip([["plant"]] + roles, procs) if p.returncode != 0]
    if bad:
        raise RuntimeError(f"kairos-floor exited badly: {bad} (stderr in {logs})")
    res = plant_result(out, logs)
    res["processes"] = len(procs)
    return res


def slope_kb_per_min(points, skip_s=3.0):
    pts = [(t, kb) for t, kb in points if t >= skip_s]
    if len(pts) < 3:
        return None
    n = len(pts)
    mt = sum(t for t, _ in pts) / n
    mk = sum(k for _, k in pts) / n
    den = sum((t - mt) ** 2 for t, _ in pts)
    return 60.0 * sum((t - mt) * (k - mk) for t, k in pts) / den if den else None


def median(xs):
    """None for no values (a run that measured nothing, e.g. no command reached the plant)."""
    xs = sorted(xs)
    if not xs:
        return None
    return xs[len(xs) // 2] if len(xs) % 2 else 0.5 * (xs[len(xs) // 2 - 1] + xs[len(xs) // 2])


def security_cost(a):
    """Off and on alternately (off, on, off, on, ...), so that both see the same machine load."""
    base = os.path.join(SCEN, "paper-baseline.yaml")
    sec = os.path.join(a.out, "security-artifacts")
    sh([os.path.join(a.bin, "kairos-launch"), "--scenario", base, "--make-security", sec], timeout=60)
    reps = 1 if a.quick else 3
    horizon_lock = 5 if a.quick else 20
    horizon_rt = 3 if a.quick else 30
    rows = {"off": {"lockstep_steps_per_s": [], "first_step_s": [], "latency_p50_ms": [], "latency_p99_ms": [],
                    "missing_command_steps": [], "rss_max_kb": []},
            "on": {"lockstep_steps_per_s": [], "first_step_s": [], "latency_p50_ms": [], "latency_p99_ms": [],
                   "missing_command_steps": [], "rss_max_kb": [], "startup_retries": []}}
    for rep in range(reps):
        for mode in ("off", "on"):
            extra = ["--security", sec] if mode == "on" else []
            print(f"security {mode}: lockstep {horizon_lock} s, real time 100 Hz {horizon_rt} s (repetition {rep + 1}/{reps}) ...",
                  flush=True)
            s, _ = launch(a, base, os.path.join(a.out, f"security-{mode}-lockstep-{rep}"),
                          extra + ["--set", f"time.horizon={horizon_lock}"], timeout=300)
            r = rows[mode]
            r["lockstep_steps_per_s"].append(s["steps_per_second"])
            r["first_step_s"].append(s.get("launch_to_first_step_s"))
            if mode == "on":
                r["startup_retries"].append(sum(1 for e in s.get("process_faults", []) if e.get("event") == "startup retried"))
            s, samples = launch(a, base, os.path.join(a.out, f"security-{mode}-realtime-{rep}"),
                                extra + ["--mode", "realtime", "--set", f"time.horizon={horizon_rt}"],
                                timeout=horizon_rt * 3 + 120, sample_rss=True)
            lat = s["realtime"]["command_latency_ms"]
            if not lat.get("samples"):
                print(f"  security {mode}, real time: no command reached the plant ({s['realtime']['missing_command_steps']} "
                      f"missing command-steps; {os.path.join(a.out, f'security-{mode}-realtime-{rep}')}); no latency from "
                      f"this run", flush=True)
            r["latency_p50_ms"].append(lat["p50"])
            r["latency_p99_ms"].append(lat["p99"])
            r["missing_command_steps"].append(s["realtime"]["missing_command_steps"])
            r["rss_max_kb"].append(max((max(k for _, k in pts) for name, pts in samples.items() if "agent" in name), default=0))
    out = {"repetitions": reps, "lockstep_horizon_s": horizon_lock, "realtime_horizon_s": horizon_rt, "runs": rows}
    med = {m: {k: median([x for x in v if x is not None]) for k, v in rows[m].items() if v} for m in rows}
    out["median"] = med
    out["ratio_on_off"] = {k: med["on"][k] / med["off"][k] for k in ("lockstep_steps_per_s", "latency_p50_ms", "latency_p99_ms", "rss_max_kb")
                           if med["off"].get(k) and med["on"].get(k) is not None}
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--quick", action="store_true")
    p.add_argument("--long", action="store_true", help="also a 10-minute real-time run for memory growth")
    p.add_argument("--domain", type=int, default=60)
    p.add_argument("--skip", default="", help="comma-separated parts to skip: micro,floor,realtime,security")
    p.add_argument("--cases", default="", help="floor: only these comma-separated cases (paper, ring4, random8, ...)")
    p.add_argument("--rounds", type=int, default=1,
                   help="floor: rounds per case, the floor and Kairos alternating which goes first; the table gives "
                        "medians and the range of the per-round ratios (one run moves a case by about 0.15 on a 2-core host)")
    a = p.parse_args()
    if a.rounds < 1:
        p.error("--rounds must be at least 1")
    os.makedirs(a.out, exist_ok=True)
    skip = set(filter(None, a.skip.split(",")))
    result = {"quick": a.quick, "machine": {"cores": os.cpu_count()}, "started": time.strftime("%Y-%m-%d %H:%M:%S")}

    if "micro" not in skip:
        print("micro benchmarks ...", flush=True)
        result["micro"] = micro(a, a.out)

    if "floor" not in skip:
        cases = [("paper", os.path.join(SCEN, "paper-baseline.yaml"), 4)]
        sizes = [4] if a.quick else [4, 8, 16, 32]
        graphs = ["ring"] if a.quick else ["ring", "random"]
        for n in sizes:
            for g in graphs:
                path = os.path.join(a.out, f"scenario-{g}{n}.yaml")
                sh([sys.executable, os.path.join(HERE, "make_scenario.py"), str(n), g, path, "--horizon", "100"], timeout=30)
                cases.append((f"{g}{n}", path, n))
        transports = ["default"] if a.quick else ["shm", "udp"]
        rows = []
        wanted = set(filter(None, a.cases.split(",")))
        unknown = wanted - {name for name, _, _ in cases}
        if unknown:
            p.error(f"--cases: no case {', '.join(sorted(unknown))} (there are {', '.join(c[0] for c in cases)})")
        for name, path, n in cases:
            if wanted and name not in wanted:
                continue
            steps = 200 if a.quick else max(300, 6000 // n)
            for tr in transports:
                print(f"lockstep {name} {tr}: {steps} steps, {a.rounds} round(s) ...", flush=True)
                # A failed pair (a Fast DDS abort under load, seen at 35 processes) is run again, up to 3
                # attempts, and counted; a case that fails 3 times is recorded with its error. With
                # several rounds, the floor and Kairos alternate which goes first.
                errors, floors, kairos = [], [], []

                def pair(r, attempt):
                    """One round: (floor's result, Kairos's summary), the floor first in even rounds."""
                    def run_floor():
                        return floor(a, path, steps, tr, timeout=600, logs=os.path.join(
                            a.out, "floor-logs", f"{name}-{tr}-round-{r + 1}-attempt-{attempt + 1}"))

                    def run_kairos():
                        return launch(a, path, os.path.join(a.out, f"run-{name}-{tr}"),
                                      ["--transport", tr, "--set", f"time.horizon={steps * 0.01:g}"], timeout=900)[0]
                    if r % 2 == 0:
                        fl = run_floor()
                        return fl, run_kairos()
                    ks = run_kairos()
                    return run_floor(), ks
                for r in range(a.rounds):
                    for attempt in range(3):
                        try:
                            fl, ks = pair(r, attempt)
                            floors.append(fl), kairos.append(ks)
                            break
                        except RuntimeError as e:
                            errors.append(str(e)[:600])
                            print(f"  attempt {attempt + 1} failed: {str(e).splitlines()[0]}", flush=True)
                    if len(floors) <= r:
                        break
                if len(floors) < a.rounds:
                    rows.append({"case": name, "followers": n, "transport": tr, "steps": steps, "failed": errors})
                    continue
                fs = [f["steps_per_second"] for f in floors]
                kss = [k["steps_per_second"] for k in kairos]
                fl = sorted(floors, key=lambda f: f["steps_per_second"])[len(floors) // 2]  # the median round's ticks
                rows.append({"case": name, "followers": n, "processes": fl["processes"], "transport": tr, "steps": steps,
                             "failed_attempts": errors, "rounds": a.rounds,
                             "floor_steps_per_s": median(fs), "floor_steps_per_s_rounds": fs,
                             "floor_tick_ms_p50": fl["tick_ms_p50"],
                             "floor_tick_ms_p99": fl["tick_ms_p99"], "floor_discovery_s": fl["discovery_s"],
                             "kairos_steps_per_s": median(kss), "kairos_steps_per_s_rounds": kss,
                             "ratio": median(kss) / median(fs),
                             "ratio_rounds": [k / f for k, f in zip(kss, fs)],
                             "kairos_first_step_s": kairos[-1].get("launch_to_first_step_s"),
                             "kairos_repeats": kairos[-1].get("messages", {}).get("step_repeats")})
                result["lockstep"] = rows  # what is measured so far survives a crash or an interrupt
                json.dump(result, open(os.path.join(a.out, "bench.json"), "w"), indent=2)
        result["lockstep"] = rows

    if "realtime" not in skip:
        rt = []
        horizon = 3 if a.quick else 30
        for hz, dt in ((100, 0.01), (1000, 0.001)):
            print(f"real time {hz} Hz for {horizon} s ...", flush=True)
            s, samples = launch(a, os.path.join(SCEN, "paper-baseline.yaml"), os.path.join(a.out, f"realtime-{hz}"),
                                ["--mode", "realtime", "--set", f"time.dt={dt}", "--set", f"time.horizon={horizon}"],
                                timeout=horizon * 3 + 60, sample_rss=(hz == 100))
            r = s["realtime"]
            row = {"rate_hz": hz, "seconds": horizon, "steps": s["steps"],
                   "latency_ms": r["command_latency_ms"], "age_steps": r["command_age_steps"],
                   "stale_command_steps": r["stale_command_steps"], "missing_command_steps": r["missing_command_steps"],
                   "overrun_steps": r["overrun_steps"], "verdict": s["verdict"]}
            if samples:
                row["rss_kb"] = {name: {"max": max(k for _, k in pts), "slope_kb_per_min": slope_kb_per_min(pts)}
                                 for name, pts in sorted(samples.items())}
            rt.append(row)
        result["realtime"] = rt
        if a.long:
            print("real time 100 Hz for 600 s (memory growth) ...", flush=True)
            s, samples = launch(a, os.path.join(SCEN, "paper-baseline.yaml"), os.path.join(a.out, "realtime-long"),
                                ["--mode", "realtime", "--set", "time.horizon=600"], timeout=800, sample_rss=True)
            result["memory_long"] = {"seconds": 600, "verdict": s["verdict"], "realtime": s["realtime"],
                                     "rss_kb": {name: {"first": pts[0][1], "max": max(k for _, k in pts), "last": pts[-1][1],
                                                       "slope_kb_per_min": slope_kb_per_min(pts, 30.0)}
                                                for name, pts in sorted(samples.items())}}

    if "security" not in skip:
        result["security"] = security_cost(a)

    json.dump(result, open(os.path.join(a.out, "bench.json"), "w"), indent=2)
    md = markdown(result)
    open(os.path.join(a.out, "bench.md"), "w").write(md)
    print(md)
    print(f"results: {a.out}/bench.json, {a.out}/bench.md")


def security_markdown(x):
    m, q = x["median"], x["ratio_on_off"]
    L = ["", f"DDS-Security cost (paper baseline, medians of {x['repetitions']} alternating off/on pairs):", "",
         "| security | lockstep steps/s | launch to first step [s] | 100 Hz latency p50 / p99 [ms] | missing cmd steps | agent RSS max [MB] |",
         "|---|---|---|---|---|---|"]
    def f(v, key, spec, scale=1.0):  # a median of nothing (no run measured it) is shown as a dash
        return "—" if v.get(key) is None else format(v[key] / scale, spec)
    for k in ("off", "on"):
        v = m[k]
        L.append(f"| {k} | {f(v, 'lockstep_steps_per_s', '.0f')} | {f(v, 'first_step_s', '.2f')} | {f(v, 'latency_p50_ms', '.3f')} / "
                 f"{f(v, 'latency_p99_ms', '.3f')} | {f(v, 'missing_command_steps', '.0f')} | {f(v, 'rss_max_kb', '.1f', 1024)} |")
    L.append(f"| on / off | {q.get('lockstep_steps_per_s', 0):.2f} | | {q.get('latency_p50_ms', 0):.2f} / {q.get('latency_p99_ms', 0):.2f} | | "
             f"{q.get('rss_max_kb', 0):.2f} |")
    return "\n".join(L) + "\n"


def markdown(r):
    L = [f"# Kairos benchmarks ({r['started']}, {r['machine']['cores']} cores{', quick' if r['quick'] else ''})", ""]
    if "micro" in r:
        L += ["| micro benchmark | time |", "|---|---|"]
        for k, v in r["micro"].items():
            L.append(f"| {k} | {v['real_time']:.3f} {v['unit']} |")
        L.append("")
    if "lockstep" in r:
        rounds = max((x.get("rounds", 1) for x in r["lockstep"]), default=1)
        if rounds > 1:
            L += [f"Medians of {rounds} rounds per case (the floor and Kairos alternating which goes first); "
                  "the ratio is of the medians, beside the range of the per-round ratios.", ""]
        L += ["| case | followers | processes | transport | floor steps/s | Kairos steps/s | Kairos / floor | "
              "per-round ratios | floor tick p50/p99 [ms] | first step [s] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
        for x in r["lockstep"]:
            if "failed" in x:
                L.append(f"| {x['case']} | {x['followers']} | | {x['transport']} | FAILED 3 times: {x['failed'][-1].splitlines()[0]} | | | | | |")
                continue
            rr = x.get("ratio_rounds", [x["ratio"]])
            L.append(f"| {x['case']} | {x['followers']} | {x['processes']} | {x['transport']} | {x['floor_steps_per_s']:.0f} | "
                     f"{x['kairos_steps_per_s']:.0f} | {x['ratio']:.2f} | {min(rr):.2f}–{max(rr):.2f} | "
                     f"{x['floor_tick_ms_p50']:.2f} / {x['floor_tick_ms_p99']:.2f} | {x['kairos_first_step_s']:.2f} |")
        retried = [f"{x['case']} {x['transport']} ({len(x['failed_attempts'])})" for x in r["lockstep"] if x.get("failed_attempts")]
        if retried:
            L += ["", "Retried after a failed attempt (count): " + ", ".join(retried) + "; errors in bench.json."]
        L.append("")
    if "realtime" in r:
        L += ["| real time | steps | latency p50 / p99 / max [ms] | age p99 / max [steps] | stale | missing | overruns |",
              "|---|---|---|---|---|---|---|"]
        for x in r["realtime"]:
            lat, age = x["latency_ms"], x["age_steps"]
            L.append(f"| {x['rate_hz']} Hz, {x['seconds']} s | {x['steps']} | {lat['p50']:.3f} / {lat['p99']:.3f} / {lat['max']:.3f} | "
                     f"{age['p99']:.0f} / {age['max']:.0f} | {x['stale_command_steps']} | {x['missing_command_steps']} | {x['overrun_steps']} |")
        L.append("")
        for x in r["realtime"]:
            if "rss_kb" in x:
                L += [f"| process ({x['rate_hz']} Hz run) | max RSS [MB] | slope [kB/min] |", "|---|---|---|"]
                for name, v in x["rss_kb"].items():
                    sl = v["slope_kb_per_min"]
                    L.append(f"| {name} | {v['max'] / 1024:.1f} | {'n/a' if sl is None else f'{sl:.1f}'} |")
                L.append("")
    if "memory_long" in r:
        m = r["memory_long"]
        L += ["| process (600 s at 100 Hz) | first / max / last RSS [MB] | slope after 30 s [kB/min] |", "|---|---|---|"]
        for name, v in m["rss_kb"].items():
            sl = v["slope_kb_per_min"]
            L.append(f"| {name} | {v['first'] / 1024:.1f} / {v['max'] / 1024:.1f} / {v['last'] / 1024:.1f} | "
                     f"{'n/a' if sl is None else f'{sl:.2f}'} |")
        L.append("")
    if "security" in r:
        L.append(security_markdown(r["security"]))
    return "\n".join(L)


if __name__ == "__main__":
    main()
