#!/usr/bin/env python3
"""Did learning help? For each scaling: the fixed critic (the baseline
scenario), the control (the learned scenario with learning.hand_over=false:
same exploration and certification, never hands over) and the learned run,
in process (kairos-sim). Per run: entry time, final ||e||, total J, J after
the latest first hand-over t_L (the control's J over the same [t_L, T], from
its telemetry's cumulative cost columns), hand-overs accepted per agent.

    learning-table.py --bin BUILD/bin --out DIR [--scenario F] [--baseline F] [--scales 0.5,1,...] [--set k=v ...]

Writes DIR/learning.json and DIR/learning.md and prints the table. The
criteria of the learning issue are checked per scaling (column "criteria"):
every agent hands over, J[t_L,T] learned <= 0.7 x control, no agent worse
than its control by more than 2 %, final ||e|| <= fixed, deadline met,
|u| < u_bar, no non-finite value.
"""
import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

from runlib import cost_after, write_results

HERE = os.path.dirname(os.path.abspath(__file__))
S = os.path.join(HERE, "scenarios")


def sim(binary, scenario, scale, out, sets):
    cmd = [os.path.join(binary, "kairos-sim"), "--scenario", scenario, "--scale", str(scale), "--out", out,
           "--no-plots", "-q"]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        sys.exit(f"learning-table: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    return json.load(open(os.path.join(out, "summary.json")))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", required=True, help="the build's bin directory (kairos-sim)")
    p.add_argument("--out", required=True)
    p.add_argument("--scenario", default=os.path.join(S, "paper-learned.yaml"))
    p.add_argument("--baseline", default=os.path.join(S, "paper-baseline.yaml"),
                   help="the fixed-critic scenario to compare with")
    p.add_argument("--scales", default="0.5,1,1.5,2,2.5")
    p.add_argument("--set", action="append", default=[], help="an override for the learned and control runs")
    p.add_argument("--baseline-set", action="append", default=[], help="an override for the fixed-critic runs")
    p.add_argument("--learning-from", metavar="FILE",
                   help="learn on the --baseline scenario with FILE's learning section (and its "
                        "deadline.informativity_bound): e.g. a graph of your own with paper-learned.yaml's learner")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.learning_from:
        import yaml
        with open(a.baseline) as f:
            scen = yaml.safe_load(f)
        with open(a.learning_from) as f:
            src = yaml.safe_load(f)
        scen["learning"] = src["learning"]
        if "informativity_bound" in src.get("deadline", {}):
            scen.setdefault("deadline", {})["informativity_bound"] = src["deadline"]["informativity_bound"]
            # The fixed runs' J in the same cost: lambda_x is synthesised from T_p and bar T_E
            # (the fixed critic's law does not depend on it).
            a.baseline_set = a.baseline_set + [f"deadline.informativity_bound={src['deadline']['informativity_bound']}"]
        scen["name"] = str(scen.get("name", "scenario")) + "-learned"
        a.scenario = os.path.join(a.out, "learned.yaml")
        with open(a.scenario, "w") as f:
            yaml.safe_dump(scen, f, sort_keys=False)
    scales = a.scales.split(",")
    jobs = []
    for sc in scales:
        jobs.append(("fixed", sc, a.baseline, a.baseline_set))
        jobs.append(("control", sc, a.scenario, a.set + ["learning.hand_over=false"]))
        jobs.append(("learned", sc, a.scenario, a.set))
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        futs = {(k, sc): ex.submit(sim, a.bin, scen, sc, os.path.join(a.out, f"{k}-{sc}"), sets)
                for k, sc, scen, sets in jobs}
        res = {key: f.result() for key, f in futs.items()}
    rows, lines = [], []
    lines.append("| s | run | entry [s] | final ‖e‖ | J total | J[t_L, T] | t_L [s] | hand-overs per agent | criteria |")
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for sc in scales:
        fixed, control, learned = res[("fixed", sc)], res[("control", sc)], res[("learned", sc)]
        after = learned["cost"]["after_handover"]
        t_l = after["from_s"] if after else None
        ctrl_after = cost_after(os.path.join(a.out, f"control-{sc}", "telemetry.csv"), t_l) if t_l is not None else None
        fixed_after = cost_after(os.path.join(a.out, f"fixed-{sc}", "telemetry.csv"), t_l) if t_l is not None else None
        accepted = [ag["updates_accepted"] for ag in learned["agents"]]
        ratio = after["total"] / sum(ctrl_after) if after else None
        per_agent = [x / y for x, y in zip(after["per_agent"], ctrl_after)] if after else []
        fails = []
        if min(accepted) < 1:
            fails.append("an agent never handed over")
        if ratio is None or ratio > 0.7:
            fails.append("J ratio > 0.7" if ratio is not None else "no hand-over")
        if per_agent and max(per_agent) > 1.02:
            fails.append("an agent > 1.02 x its control")
        if learned["formation_error_final"] > fixed["formation_error_final"]:
            fails.append("final ||e|| above fixed")
        if not learned["deadline_met"]:
            fails.append("deadline missed")
        if not learned["command_bound_held"]:
            fails.append("|u| bound")
        if learned["nonfinite_values"]:
            fails.append("non-finite values")
        row = {"scale": float(sc), "t_L": t_l, "J_after_ratio": ratio, "J_after_ratio_per_agent": per_agent,
               "criteria_failed": fails}
        for name, j, ja in (("fixed", fixed, fixed_after), ("control", control, ctrl_after),
                            ("learned", learned, after["per_agent"] if after else None)):
            row[name] = {"entry_time_s": j["entry_time_s"], "formation_error_final": j["formation_error_final"],
                         "J": j["cost"]["total"], "J_after_t_L": sum(ja) if ja else None,
                         "J_after_t_L_per_agent": ja,
                         "accepted": [ag.get("updates_accepted", 0) for ag in j["agents"]],
                         "certified_not_handed_over": [ag.get("certified_not_handed_over", 0) for ag in j["agents"]],
                         "deadline_met": j["deadline_met"]}
            entry = "never" if j["entry_time_s"] is None else f"{j['entry_time_s']:.2f}"
            jl = "" if not ja else f"{sum(ja):.1f}"
            crit = ""
            if name == "learned":
                crit = (f"ratio {ratio:.2f}; " if ratio is not None else "") + ("met" if not fails else "; ".join(fails))
            ho = "/".join(str(x) for x in row[name]["accepted"]) if name == "learned" else (
                "certified " + "/".join(str(x) for x in row[name]["certified_not_handed_over"]) if name == "control" else "")
            lines.append(f"| {sc} | {name} | {entry} | {j['formation_error_final']:.3f} | {j['cost']['total']:.1f} | {jl} | "
                         f"{'' if t_l is None else f'{t_l:.2f}'} | {ho} | {crit} |")
        rows.append(row)
    write_results(a.out, "learning", rows, lines)


if __name__ == "__main__":
    main()
