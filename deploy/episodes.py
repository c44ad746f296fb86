#!/usr/bin/env python3
"""Episode to episode: K runs in a row, each agent starting from what the
run before taught it (critic.initial_from).

    episodes.py --scenario F --episodes K --scale S --out DIR [--distributed] [--bin BUILD/bin]
                [--carry plan|learned] [--plan-tolerance X] [--explore-planned]
                [--baseline F] [--set key=value ...]

--carry plan (the default): more than 99 % of J is the transient of the
first seconds, which the critic learned near chi = 0 says nothing about.
After the first episode each agent tries the planned transient
("transient_plan": true, agent/transient_plan.hpp): from its chi_i(0) and its
own running cost it picks the line chi_v = -r chi_p whose closed-form
sliding cost is least, and a quadratic_bowl critic sliding on it is in
charge from the first step. A plan is certified by what it predicted: the
agent keeps it while its measured J_i stays within --plan-tolerance of the
closed form (default 0.25: 1/1.25 <= J_i / predicted <= 1.25, summary
agents[].transient) or, where its neighbours' motion moves chi_i more than
the closed form knows, while J_i stays below the J_i of its last episode
before the plan; otherwise it returns to the critic it started the first
episode with and keeps it. In planned episodes the exploration is off
(--explore-planned keeps it): the planned critic is certifiable as it
stands and the in-run learner still hands over.
--carry learned: the critic in charge at the end of the episode is carried
(the previous scheme; docs/learning.md shows why it fails in the transient).

--carry learned has a guard: an agent carries its newest critic while its
own J_i over the whole run does not rise, and at the first rise returns to
the start of its best episode and keeps it.

The baseline's J is accounted with the episodes' lambda_x (its law does not
depend on it; a learning section's deadline.informativity_bound moves the
synthesised value).

Each episode is a kairos-sim run (or, with --distributed, a kairos-launch
lockstep run, which equals it value for value) in DIR/episode-<k>; the
critics it starts from are DIR/critics-<k>.json. Prints and writes
DIR/episodes.md, DIR/episodes.json and DIR/episodes.png: per episode the
entry time, final ||e||, total J (and its ratio to the fixed-critic
baseline's), J after hand-over, hand-overs accepted per agent, the agents on
a planned transient and the agents the guard froze.
"""
import argparse
import json
import math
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


def scenario_critic(agent):
    """The scenario's own critic, as a record critic.initial_from reads."""
    return {"id": agent["id"], "learned_in_charge": False, "weights_final": agent["weights_initial"]}


def plan_check(agent, j_measured):
    """J_i measured / the closed-form cost of the planned way in, or None."""
    t = agent.get("transient") or {}
    predicted = t.get("predicted_cost_planned")
    return j_measured / predicted if predicted else None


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
    p.add_argument("--carry", choices=("plan", "learned"), default="plan",
                   help="plan: the certified transient plan (default); learned: the critic in charge at the end")
    p.add_argument("--plan-tolerance", type=float, default=0.25,
                   help="a plan is kept while 1/(1+X) <= J_i / predicted <= 1+X (default 0.25)")
    p.add_argument("--explore-planned", action="store_true", help="keep the exploration in planned episodes")
    p.add_argument("--set", action="append", default=[], help="an override for every episode (repeatable)")
    args = p.parse_args()
    if args.episodes < 1:
        sys.exit("episodes: --episodes must be at least 1")
    if not args.plan_tolerance > 0:
        sys.exit("episodes: --plan-tolerance must be positive")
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
    # agent, the start of its best episode.
    best = {}       # agent id -> (J_i, the record that episode started from)
    frozen = set()  # agents whose J_i rose once: they keep their best start
    last_j = {}
    first_start = {}  # agent id -> the record of its first episode
    before_plan = {}  # agent id -> its J_i in the episode before its first plan
    carry = None
    for k in range(1, args.episodes + 1):
        sets = list(args.set)
        if carry is not None:
            path = os.path.abspath(os.path.join(args.out, f"critics-{k}.json"))
            with open(path, "w") as f:
                json.dump({"agents": carry}, f, indent=2)
            sets.append(f"critic.initial_from={path}")
            if any(c.get("transient_plan") for c in carry) and not args.explore_planned:
                sets.append("learning.excitation={kind: none}")
        out = os.path.join(args.out, f"episode-{k}")
        print(f"episodes: episode {k} of {args.episodes} ...", file=sys.stderr, flush=True)
        j = run(args, scenario, out, sets)
        if k == 1 and base and not math.isclose(base["design"]["lambda_x"], j["design"]["lambda_x"], rel_tol=1e-12):
            # The same J for both: lambda_x is synthesised from T_p and bar T_E, which
            # a learning section can move; it does not enter the fixed critic's law.
            lam = j["design"]["lambda_x"]
            print(f"episodes: the baseline's lambda_x {base['design']['lambda_x']:.6g} is not the episodes' {lam:.6g}; "
                  f"its J is accounted again with cost.lambda_x={lam!r}", file=sys.stderr)
            base = run(argparse.Namespace(**{**vars(args), "distributed": False}), os.path.abspath(args.baseline),
                       os.path.join(args.out, "baseline"), [f"cost.lambda_x={lam!r}"])
        per_agent = j["cost"]["per_agent"]
        new_carry = []
        started = {c["id"]: c for c in carry} if carry is not None else {}
        checks = {}
        for a in j["agents"]:
            i = a["id"]
            ji = per_agent[i - 1]
            start = started.get(i, scenario_critic(a))
            first_start.setdefault(i, start)
            if i not in best or ji < best[i][0]:
                best[i] = (ji, start)
            # The guard of --carry learned. A certified plan answers to its own
            # prediction instead: in a coupled graph J_i also rises when the
            # neighbours' plans change chi_i, which is no fault of agent i's.
            if args.carry == "learned" and i in last_j and ji > last_j[i] and i not in frozen:
                frozen.add(i)
            last_j[i] = ji
            if i in frozen:
                new_carry.append(best[i][1])
            elif args.carry == "learned":
                new_carry.append(critic_of(a))
            elif not start.get("transient_plan"):
                before_plan[i] = ji
                new_carry.append({"id": i, "transient_plan": True})  # try the plan next
            else:
                checks[i] = plan_check(a, ji)
                came_true = checks[i] is not None and 1 / (1 + args.plan_tolerance) <= checks[i] <= 1 + args.plan_tolerance
                if not came_true and not ji < before_plan[i]:
                    frozen.add(i)  # neither predicted nor better than before: back to the first start
                    best[i] = (ji, first_start[i])
                    new_carry.append(first_start[i])
                else:
                    new_carry.append(start)
        carry = new_carry
        after = j["cost"]["after_handover"]
        rows.append({"episode": k, "entry_time_s": j["entry_time_s"], "formation_error_final": j["formation_error_final"],
                     "deadline_met": j["deadline_met"], "J": j["cost"]["total"], "J_per_agent": per_agent,
                     "J_over_baseline": j["cost"]["total"] / base["cost"]["total"] if base else None,
                     "J_after_handover": after["total"] if after else None,
                     "accepted": [a["updates_accepted"] for a in j["agents"]],
                     "planned": sorted(c["id"] for c in started.values() if c.get("transient_plan")),
                     "plan_check": checks, "frozen_after": sorted(frozen)})
    lines = ["| episode | entry [s] | final ‖e‖ | J | J / baseline | J after hand-over | hand-overs per agent | planned transient | guard froze |",
             "|---|---|---|---|---|---|---|---|---|"]
    if base:
        lines.append(f"| baseline | {base['entry_time_s']:.2f} | {base['formation_error_final']:.3f} | {base['cost']['total']:.1f} | 1 | | | | |")
    for r in rows:
        entry = "never" if r["entry_time_s"] is None else f"{r['entry_time_s']:.2f}"
        ratio = "" if r["J_over_baseline"] is None else f"{r['J_over_baseline']:.3f}"
        after = "none" if r["J_after_handover"] is None else f"{r['J_after_handover']:.1f}"
        lines.append(f"| {r['episode']} | {entry} | {r['formation_error_final']:.3f} | {r['J']:.1f} | {ratio} | {after} | "
                     f"{'/'.join(str(x) for x in r['accepted'])} | {','.join(str(x) for x in r['planned']) or '-'} | "
                     f"{','.join(str(x) for x in r['frozen_after']) or '-'} |")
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
