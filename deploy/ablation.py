#!/usr/bin/env python3
"""The learning ablation: configuration x scaling -> deadline met, entry
time, final ||e||, max |u|, relative weight change, hand-overs accepted /
rejected. In process (kairos-sim), so it takes seconds.

    ablation.py --bin BUILD/bin --out DIR
Writes DIR/ablation.json and DIR/ablation.md and prints the table.
"""
import argparse
import json
import os
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
S = os.path.join(HERE, "scenarios")
PROBE = ["learning.excitation.kind=sines", "learning.excitation.amplitude=0.05",
         "learning.excitation.frequencies=[1.3, 2.9, 4.7]", "learning.excitation.stop=8.0"]
CONFIGS = [
    ("baseline (fixed critic)", "paper-baseline.yaml", []),
    ("paper, literal learning", "paper.yaml", []),
    ("certified off-policy", "paper-learned.yaml", []),
    ("certified off-policy + probe", "paper-learned.yaml", PROBE),
    ("certified, no neighbour compensation", "paper-learned.yaml", ["learning.compensate_neighbours=false"]),
    ("certified + probe, no two-power shaping", "paper-learned.yaml", PROBE + ["cost.lambda_x=0"]),
    ("uncertified off-policy (every candidate handed over)", "paper-learned.yaml", ["learning.certification.enabled=false"]),
    ("uncertified + probe", "paper-learned.yaml", PROBE + ["learning.certification.enabled=false"]),
]
SCALES = ["0.5", "1", "1.5", "2", "2.5"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    rows = []
    for k, (name, scenario, sets) in enumerate(CONFIGS):
        out = os.path.join(a.out, f"config-{k}")
        cmd = [os.path.join(a.bin, "kairos-sim"), "--scenario", os.path.join(S, scenario), "--sweep", ",".join(SCALES),
               "--out", out, "--no-plots", "-q"]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600)
        for sc in SCALES:
            j = json.load(open(os.path.join(out, f"scale-{sc}", "summary.json")))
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
                         "sigma_min_max": max(x["sigma_min"] for x in ag)})
    os.makedirs(a.out, exist_ok=True)
    json.dump(rows, open(os.path.join(a.out, "ablation.json"), "w"), indent=2)
    lines = ["| configuration | s | deadline met | entry [s] | final ‖e‖ | max \\|u\\| | ΔW/W (max) | hand-overs acc./rej. | top rejection | max σ_min |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        top = max(r["rejections_by_reason"].items(), key=lambda kv: kv[1])[0] if r["rejections_by_reason"] else ""
        entry = "never" if r["entry_time_s"] is None else f"{r['entry_time_s']:.2f}"
        fe = "n/a" if r["formation_error_final"] is None else f"{r['formation_error_final']:.3f}"
        lines.append(f"| {r['config']} | {r['scale']:g} | {'yes' if r['deadline_met'] else 'NO'} | {entry} | {fe} | "
                     f"{r['max_abs_u']:.4g} | {r['weights_relative_change_max']:.3g} | {r['accepted']}/{r['rejected']} | {top} | "
                     f"{r['sigma_min_max']:.2g} |")
    md = "\n".join(lines) + "\n"
    open(os.path.join(a.out, "ablation.md"), "w").write(md)
    print(md)
    print(f"results: {a.out}/ablation.json, {a.out}/ablation.md")


if __name__ == "__main__":
    main()
