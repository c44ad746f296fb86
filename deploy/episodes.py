#!/usr/bin/env python3
"""Episode to episode: K runs in a row, each agent starting from the critic
that was in charge at the end of the run before (critic.initial_from), with
a guard: an agent carries its newest critic on while its own J_i over the
whole run does not rise, and at the first rise returns to the critic of its
best episode and keeps it (the research note's guard).

    episodes.py --scenario F --episodes K --scale S --out DIR [--distributed] [--bin BUILD/bin]
                [--baseline F] [--set key=value ...]

Each episode is a kairos-sim run (or, with --distributed, a kairos-launch
lockstep run, which equals it value for value) in DIR/episode-<k>; the
critics it starts from are DIR/critics-<k>.json. Prints and writes
DIR/episodes.md, DIR/episodes.json and DIR/episodes.png: per episode the
entry time, final ||e||, total J (and its ratio to the fixed-critic
baseline's), J after hand-over, hand-overs accepted per agent, and which
agents the guard froze.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(args, scenario, out, sets):
    tool = "kairos-launch" if args.distributed else "kairos-sim"
    cmd = [os.path.join(args.bin, tool), "--scenario", scenario, "--scale", str(args.scale), "--out", out, "--no-plots"]
    if not args.distributed:
        cmd.append("-q")
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    if r.returncode != 0:
        sys.exit(f"episodes: {' '.join(cmd)} failed ({r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def critic_of(agent):
    """The critic in charge at the end of a run, in the form critic.initial_from reads."""
    learned = agent.get("learned_in_charge", False)
    c = {"id": agent["id"], "learned_in_charge": learned}
    c["weights_in_charge" if learned else "weights_final"] = agent["weights_in_charge" if learned else "weights_final"]
    return c


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", required=True)
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--scale", type=float, default=1.0)
    p.add_argument("--out", required=True)
    p.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    p.add_argument("--baseline", default=os.path.join(HERE, "scenarios", "paper-baseline.yaml"),
                   help="the fixed-critic scenario J is compared with (none: no comparison)")
    p.add_argument("--distributed", action="store_true", help="kairos-launch lockstep runs instead of kairos-sim")
    p.add_argument("--set", action="append", default=[], help="an override for every episode (repeatable)")
    args = p.parse_args()
    if args.episodes < 1:
        sys.exit("episodes: --episodes must be at least 1")
    for tool in ("kairos-sim", "kairos-launch") if args.distributed else ("kairos-sim",):
        if not os.access(os.path.join(args.bin, tool), os.X_OK):
            sys.exit(f"episodes: no {tool} in {args.bin} (build first, or pass --bin)")
    os.makedirs(args.out, exist_ok=True)
    scenario = os.path.abspath(args.scenario)
    base = None
    if args.baseline != "none":
        base = run(argparse.Namespace(**{**vars(args), "distributed": False}), os.path.abspath(args.baseline),
                   os.path.join(args.out, "baseline"), [])
    rows = []
    # J_i of an episode is what the critic it *started* with achieved (most of
    # it is the transient of the first seconds), so the guard keeps, per
    # agent, the starting critic of its best episode.
    best = {}       # agent id -> (J_i, the critic that episode started from)
    frozen = set()  # agents whose J_i rose once: they keep their best starting critic
    last_j = {}
    carry = None
    for k in range(1, args.episodes + 1):
        sets = list(args.set)
        if carry is not None:
            path = os.path.abspath(os.path.join(args.out, f"critics-{k}.json"))
            with open(path, "w") as f:
                json.dump({"agents": carry}, f, indent=2)
            sets.append(f"critic.initial_from={path}")
        out = os.path.join(args.out, f"episode-{k}")
        print(f"episodes: episode {k} of {args.episodes} ...", file=sys.stderr, flush=True)
        j = run(args, scenario, out, sets)
        per_agent = j["cost"]["per_agent"]
        new_carry = []
        started = {c["id"]: c for c in carry} if carry is not None else {}
        for a in j["agents"]:
            i = a["id"]
            ji = per_agent[i - 1]
            start = started.get(i, {"id": i, "learned_in_charge": False, "weights_final": a["weights_initial"]})
            if i not in best or ji < best[i][0]:
                best[i] = (ji, start)
            if i in last_j and ji > last_j[i] and i not in frozen:
                frozen.add(i)
            last_j[i] = ji
            new_carry.append(best[i][1] if i in frozen else critic_of(a))
        carry = new_carry
        after = j["cost"]["after_handover"]
        rows.append({"episode": k, "entry_time_s": j["entry_time_s"], "formation_error_final": j["formation_error_final"],
                     "deadline_met": j["deadline_met"], "J": j["cost"]["total"], "J_per_agent": per_agent,
                     "J_over_baseline": j["cost"]["total"] / base["cost"]["total"] if base else None,
                     "J_after_handover": after["total"] if after else None,
                     "accepted": [a["updates_accepted"] for a in j["agents"]], "frozen_after": sorted(frozen)})
    lines = ["| episode | entry [s] | final ‖e‖ | J | J / baseline | J after hand-over | hand-overs per agent | guard froze |",
             "|---|---|---|---|---|---|---|---|"]
    if base:
        lines.append(f"| baseline | {base['entry_time_s']:.2f} | {base['formation_error_final']:.3f} | {base['cost']['total']:.1f} | 1 | | | |")
    for r in rows:
        entry = "never" if r["entry_time_s"] is None else f"{r['entry_time_s']:.2f}"
        ratio = "" if r["J_over_baseline"] is None else f"{r['J_over_baseline']:.3f}"
        after = "none" if r["J_after_handover"] is None else f"{r['J_after_handover']:.1f}"
        lines.append(f"| {r['episode']} | {entry} | {r['formation_error_final']:.3f} | {r['J']:.1f} | {ratio} | {after} | "
                     f"{'/'.join(str(x) for x in r['accepted'])} | {','.join(str(x) for x in r['frozen_after']) or '-'} |")
    md = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "episodes.md"), "w") as f:
        f.write(md)
    with open(os.path.join(args.out, "episodes.json"), "w") as f:
        json.dump({"scenario": scenario, "scale": args.scale, "baseline": base["cost"]["total"] if base else None,
                   "episodes": rows}, f, indent=2)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
        ks = [r["episode"] for r in rows]
        ax[0].plot(ks, [r["J"] for r in rows], "o-", label="learned episodes")
        if base:
            ax[0].axhline(base["cost"]["total"], color="k", ls="--", label="fixed-critic baseline")
        ax[0].set_xlabel("episode"); ax[0].set_ylabel("total J"); ax[0].legend(); ax[0].set_title("cost per episode")
        ax[1].plot(ks, [r["entry_time_s"] or float("nan") for r in rows], "o-")
        if base:
            ax[1].axhline(base["entry_time_s"], color="k", ls="--")
        ax[1].set_xlabel("episode"); ax[1].set_ylabel("entry time [s]"); ax[1].set_title("entry into the residual set")
        for a in ax:
            a.set_xticks(ks)
            a.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "episodes.png"), dpi=110)
    except ImportError:
        print("episodes: no matplotlib, no episodes.png", file=sys.stderr)
    print(md)
    print(f"results: {args.out}/episodes.md, episodes.json, episodes.png")


if __name__ == "__main__":
    main()
