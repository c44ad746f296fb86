#!/usr/bin/env python3
"""The learning ablation: configuration x scaling -> deadline met, entry
time, final ||e||, max |u|, total J, J over [8 s, T] (after the
exploration, the attack on), hand-overs accepted / rejected, the most
frequent rejection. In process (kairos-sim), about a minute.

    ablation.py --bin BUILD/bin --out DIR
Writes DIR/ablation.json and DIR/ablation.md and prints the table.
"""
import argparse
import json
import os
import subprocess

from runlib import cost_after, write_results

HERE = os.path.dirname(os.path.abspath(__file__))
S = os.path.join(HERE, "scenarios")
# The previous learner: the paper's two-power gradient flow on the off-policy
# residual, in the critic's own (Gaussian bowl) basis, certified as before.
GRADIENT_FLOW = ["learning.learner.basis=same", "learning.learner.evaluation=gradient_flow", "learning.replay.period=0.05",
                 "learning.replay.stop=8", "learning.certification.start=0", "learning.certification.stop=60",
                 "learning.certification.ready_saturation=1", "learning.certification.policy_trust=0.1",
                 "learning.certification.residual_tolerance=0.2", "learning.integrator.newton_iterations=3"]
PLANNED = ["critic.initial_from={plan}", "learning.excitation={kind: none}"]
CONFIGS = [
    ("baseline (fixed critic)", "paper-baseline.yaml", []),
    ("paper, literal learning", "paper.yaml", []),
    ("control: learns and certifies, never hands over", "paper-learned.yaml", ["learning.hand_over=false"]),
    ("least squares + greedy step (paper-learned)", "paper-learned.yaml", []),
    ("  without the improvement check", "paper-learned.yaml", ["learning.certification.improvement=false"]),
    ("  without the sampled-data gain cap", "paper-learned.yaml", ["learning.certification.gain_margin=0"]),
    ("  without the position-feedback check", "paper-learned.yaml", ["learning.certification.position_feedback=0"]),
    ("  without the step back (only the full greedy step)", "paper-learned.yaml", ["learning.certification.step_back=0"]),
    ("  without the damping check", "paper-learned.yaml", ["learning.certification.damping=0"]),
    ("  without the command check", "paper-learned.yaml", ["learning.certification.command_limit=0"]),
    ("  command check at 0.5 u_bar (the research note's)", "paper-learned.yaml",
     ["learning.certification.command_limit=0.5"]),
    ("  without the readiness rule (attempts while saturated)", "paper-learned.yaml",
     ["learning.certification.ready_saturation=1", "learning.certification.unsaturated=1"]),
    ("  without exploration", "paper-learned.yaml", ["learning.excitation={kind: none}"]),
    ("  no neighbour compensation", "paper-learned.yaml", ["learning.compensate_neighbours=false"]),
    ("  no two-power shaping (lambda_x = 0)", "paper-learned.yaml", ["cost.lambda_x=0"]),
    ("  uncertified (every candidate handed over)", "paper-learned.yaml", ["learning.certification.enabled=false"]),
    # deploy/episodes.py's planned episodes: every agent plans its transient, no exploration
    ("planned transient, no learning", "paper-learned.yaml", PLANNED + ["learning.enabled=false"]),
    ("planned transient + least squares (episodes 2-5)", "paper-learned.yaml", PLANNED),
    ("gradient flow, quadratic_bowl learner", "paper-learned.yaml", ["learning.learner.evaluation=gradient_flow"]),
    ("gradient flow in the critic's basis (the previous learner)", "paper-learned.yaml", GRADIENT_FLOW),
    ("  the same, uncertified", "paper-learned.yaml", GRADIENT_FLOW + ["learning.certification.enabled=false"]),
]
SCALES = ["0.5", "1", "1.5", "2", "2.5"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    rows = []
    os.makedirs(a.out, exist_ok=True)
    plan = os.path.abspath(os.path.join(a.out, "plan.json"))
    with open(plan, "w") as f:
        json.dump({"agents": [{"id": i, "transient_plan": True} for i in range(1, 5)]}, f)
    for k, (name, scenario, sets) in enumerate(CONFIGS):
        out = os.path.join(a.out, f"config-{k}")
        cmd = [os.path.join(a.bin, "kairos-sim"), "--scenario", os.path.join(S, scenario), "--sweep", ",".join(SCALES),
               "--out", out, "--no-plots", "-q"]
        for s in sets:
            cmd += ["--set", s.replace("{plan}", plan)]
        subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600)
        for sc in SCALES:
            j = json.load(open(os.path.join(out, f"scale-{sc}", "summary.json")))
            j8 = sum(cost_after(os.path.join(out, f"scale-{sc}", "telemetry.csv"), 8.0))
            ag = j["agents"]
            reasons = {}
            for x in ag:
                for r, n in x.get("rejections_by_reason", {}).items():
                    reasons[r] = reasons.get(r, 0) + n
            rows.append({"config": name, "scale": float(sc), "learning": j["learning"], "deadline_met": j["deadline_met"],
                         "entry_time_s": j["entry_time_s"], "formation_error_final": j["formation_error_final"],
                         "max_abs_u": j["max_abs_u"], "critics_healthy": j["critics_healthy"],
                         "weights_relative_change_max": max(x["weights_relative_change"] for x in ag),
                         "accepted": sum(x.get("updates_accepted", 0) for x in ag),
                         "rejected": sum(x.get("updates_rejected", 0) for x in ag),
                         "rejections_by_reason": reasons,
                         "sigma_min_max": max(x["sigma_min"] for x in ag),
                         "J": j["cost"]["total"], "J_after_8s": j8})
    lines = ["| configuration | s | deadline met | entry [s] | final ‖e‖ | max \\|u\\| | J | J[8 s, T] | hand-overs acc./rej. | top rejection |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        top = max(r["rejections_by_reason"].items(), key=lambda kv: kv[1])[0] if r["rejections_by_reason"] else ""
        entry = "never" if r["entry_time_s"] is None else f"{r['entry_time_s']:.2f}"
        fe = "n/a" if r["formation_error_final"] is None else f"{r['formation_error_final']:.3f}"
        lines.append(f"| {r['config']} | {r['scale']:g} | {'yes' if r['deadline_met'] else 'NO'} | {entry} | {fe} | "
                     f"{r['max_abs_u']:.4g} | {r['J']:.4g} | {r['J_after_8s']:.4g} | {r['accepted']}/{r['rejected']} | {top} |")
    write_results(a.out, "ablation", rows, lines)


if __name__ == "__main__":
    main()
