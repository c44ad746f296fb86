#!/usr/bin/env python3
"""Figures of a Kairos run directory (the paper's Section VI figures).

    kairos_plots.py run DIR     DIR holds telemetry.csv and summary.json
    kairos_plots.py sweep DIR   DIR holds one run directory per scale (kairos-sim --sweep)

Writes PNG files next to the data. Needs python3-matplotlib and python3-numpy.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run_dir):
    data = np.genfromtxt(os.path.join(run_dir, "telemetry.csv"), delimiter=",", names=True)
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    return data, summary


def dims(data):
    names = data.dtype.names
    n = sum(1 for c in names if c.startswith("x0_"))
    followers = sorted({int(c[3:].split("_")[0]) for c in names if c.startswith("chi")})
    m = sum(1 for c in names if c.startswith("uc1_"))
    basis = sum(1 for c in names if c.startswith("W1_"))
    return n, m, followers, basis


def cols(data, prefix, count):
    return np.column_stack([data[f"{prefix}_{c}"] for c in range(count)])


def milestones(ax, summary, attack_start=None):
    ax.axvline(summary["deadline_s"], color="k", ls="--", lw=0.8, label=r"$T_p$")
    if summary.get("entry_time_s") is not None:
        ax.axvline(summary["entry_time_s"], color="g", ls=":", lw=0.8, label="entry")
    if attack_start is not None:
        ax.axvline(attack_start, color="r", ls=":", lw=0.8, label="FDI on")


def attack_start_of(data, followers, m):
    t = data["t"]
    on = np.zeros_like(t, dtype=bool)
    for i in followers:
        on |= np.any(np.abs(cols(data, f"ua{i}", m)) > 0, axis=1)
    return float(t[np.argmax(on)]) if on.any() else None


def plot_run(run_dir):
    data, s = load(run_dir)
    n, m, followers, basis = dims(data)
    t = data["t"]
    x0 = cols(data, "x0", n)
    ta = attack_start_of(data, followers, m)
    title = f"{s.get('scenario', '')}  scale {s['scale']:g}  —  {s.get('verdict', '')}"

    fig, axes = plt.subplots(2, m, figsize=(11, 6), sharex=True, squeeze=False)
    labels = ["x", "y", "z", "w", "a", "b", "c", "d"]
    for c in range(n):
        ax = axes[c // m][c % m]
        ax.plot(t, x0[:, c], "k", lw=1.6, label="leader")
        for i in followers:
            ax.plot(t, data[f"x{i}_{c}"], lw=1, label=f"follower {i}")
        ax.set_ylabel(("p" if c < m else "v") + "$_" + labels[c % m] + "$")
        milestones(ax, s, ta)
    axes[0][0].legend(fontsize=7, ncol=2)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("States of the leader and followers\n" + title, fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "states.png"), dpi=110)
    plt.close(fig)

    if m >= 2:
        fig, ax = plt.subplots(figsize=(7, 6))
        ax.plot(x0[:, 0], x0[:, 1], "k", lw=1.8, label="leader")
        for i in followers:
            xi = cols(data, f"x{i}", n)
            line, = ax.plot(xi[:, 0], xi[:, 1], lw=1, label=f"follower {i}")
            offs = s.get("offsets")
            if offs:
                h = np.array(offs[i - 1][:2])
                ax.plot(x0[:, 0] + h[0], x0[:, 1] + h[1], ":", color=line.get_color(), lw=1)
            ax.plot(xi[0, 0], xi[0, 1], "o", color=line.get_color(), ms=4)
        ax.set_xlabel("$p_x$")
        ax.set_ylabel("$p_y$")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7)
        ax.set_title("Trajectories (dotted: desired $x_0 + h_i$)\n" + title, fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(run_dir, "trajectories.png"), dpi=110)
        plt.close(fig)

    def per_follower(prefix, count, fname, heading, ylabel, bound=None, log=False):
        fig, axes = plt.subplots(len(followers), 1, figsize=(9, 1.8 * len(followers) + 1), sharex=True, squeeze=False)
        for r, i in enumerate(followers):
            ax = axes[r][0]
            v = cols(data, f"{prefix}{i}", count)
            for c in range(count):
                ax.plot(t, v[:, c], lw=0.9, label=f"{c}")
            if bound is not None:
                for b in bound:
                    ax.axhline(b, color="k", lw=0.6, ls="--")
                    ax.axhline(-b, color="k", lw=0.6, ls="--")
            if log:
                ax.set_yscale("symlog", linthresh=1.0)
            ax.set_ylabel(f"{ylabel} {i}")
            milestones(ax, s, ta)
        axes[-1][0].set_xlabel("t [s]")
        axes[0][0].legend(fontsize=6, ncol=min(count, 8))
        fig.suptitle(heading + "\n" + title, fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(run_dir, fname), dpi=110)
        plt.close(fig)

    per_follower("W", basis, "critic_weights.png", "Critic weights", "W", log=True)
    plot_learning(run_dir, data, s, followers, basis, title, ta)
    plot_cost(run_dir, data, s, followers, title, ta)
    per_follower("uc", m, "secure_inputs.png", r"Secure inputs $u_{ci}$ (dashed: $\pm\bar u$)", "u_c",
                 bound=s.get("u_bar"))
    per_follower("ua", m, "fdi_attacks.png", r"Actuator FDI signals $u_{ai}$", "u_a")
    per_follower("w", m, "disturbances.png", r"Disturbances $\omega_i$", "ω")

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    offs = s.get("offsets")
    for i in followers:
        xi = cols(data, f"x{i}", n)
        h = np.array(offs[i - 1]) if offs else np.zeros(n)
        e = xi - x0 - h
        axes[0].plot(t, np.linalg.norm(e[:, :m], axis=1), lw=1, label=f"follower {i}")
        axes[1].plot(t, np.linalg.norm(e[:, m:], axis=1), lw=1, label=f"follower {i}")
    axes[0].set_ylabel(r"$\|e_{p,i}\|$")
    axes[1].set_ylabel(r"$\|e_{v,i}\|$")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        milestones(ax, s, ta)
        ax.set_yscale("log")
    axes[0].legend(fontsize=7)
    fig.suptitle("Formation errors $e_i = x_i - x_0 - h_i$\n" + title, fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "formation_errors.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 4))
    chi = np.sqrt(sum(np.sum(cols(data, f"chi{i}", n) ** 2, axis=1) for i in followers))
    ax.semilogy(t, chi, lw=1.2)
    ax.axhline(s["residual_radius"], color="g", lw=0.8, ls="--", label="residual radius")
    milestones(ax, s, ta)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\|\chi(t)\|$")
    ax.legend(fontsize=7)
    ax.set_title("Coordination error\n" + title, fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "chi_norm.png"), dpi=110)
    plt.close(fig)


def plot_learning(run_dir, data, s, followers, basis, title, ta):
    """Certified off-policy learning: per agent and learner weight, the
    weights in charge (a step at every accepted hand-over) and every
    candidate (filled: certified, hollow: refused), each weight on its own
    scale."""
    agents = s.get("agents", [])
    if not any(a.get("candidates") for a in agents):
        return
    t = data["t"]
    k = max(len(c["weights"]) for a in agents for c in a.get("candidates", []) if c.get("weights"))
    names = ["a (position)", "b (cross)", "c (velocity)"] if k == 3 else [f"W{c}" for c in range(k)]
    fig, axes = plt.subplots(len(followers), k, figsize=(3.6 * k, 1.9 * len(followers) + 1), sharex=True, squeeze=False)
    for r, i in enumerate(followers):
        ag = next((a for a in agents if a.get("id") == i), {})
        cands = ag.get("candidates", [])
        for c in range(k):
            ax = axes[r][c]
            if basis >= k:  # the learned critic in charge: the last k W columns (NaN while another is in charge)
                w = data[f"W{i}_{basis - k + c}"]
                ax.plot(t, w, "C0", lw=1.4, label="in charge")
            ok = [(x["t"], x["weights"][c]) for x in cands if x.get("weights") and x.get("certified")]
            bad = [(x["t"], x["weights"][c]) for x in cands if x.get("weights") and not x.get("certified")]
            if ok:
                ax.plot(*zip(*ok), "o", color="C2", ms=3.5, label="certified candidate")
            if bad:
                ax.plot(*zip(*bad), "o", mfc="none", color="C3", ms=3.5, label="refused candidate")
            for h in ag.get("accepted_at_s", []):
                ax.axvline(h, color="C2", lw=0.4, alpha=0.5)
            milestones(ax, s, ta)
            if r == 0:
                ax.set_title(names[c], fontsize=8)
            if c == 0:
                ax.set_ylabel(f"agent {i}")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0][0].legend(fontsize=6)
    fig.suptitle("Learned critic: weights in charge, candidates, hand-overs (green lines)\n" + title, fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "learning.png"), dpi=110)
    plt.close(fig)


def plot_cost(run_dir, data, s, followers, title, ta):
    """The cumulative cost J_i(t) of every agent (telemetry cost<i>)."""
    if f"cost{followers[0]}" not in data.dtype.names:
        return
    t = data["t"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    total = sum(data[f"cost{i}"] for i in followers)
    for i in followers:
        axes[0].plot(t, data[f"cost{i}"], lw=1, label=f"agent {i}")
    axes[0].plot(t, total, "k", lw=1.4, label="sum")
    axes[0].set_yscale("log")
    axes[0].set_ylabel(r"$J_i(t) = \int_0^t Q_{ii} + U\,d\tau$")
    after = (s.get("cost") or {}).get("after_handover")
    t0 = after["from_s"] if after else 8.0
    mask = t >= t0
    for i in followers:
        c = data[f"cost{i}"]
        axes[1].plot(t[mask], c[mask] - c[mask][0], lw=1, label=f"agent {i}")
    axes[1].set_ylabel(f"J over [{t0:g} s, t]" + (" (from the latest first hand-over)" if after else ""))
    for ax in axes:
        milestones(ax, s, ta)
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=7)
    fig.suptitle("Cumulative cost\n" + title, fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "cost.png"), dpi=110)
    plt.close(fig)


def plot_sweep(sweep_dir):
    runs = []
    for name in sorted(os.listdir(sweep_dir)):
        d = os.path.join(sweep_dir, name)
        if os.path.isfile(os.path.join(d, "telemetry.csv")):
            data, s = load(d)
            runs.append((s["scale"], data, s))
    if not runs:
        raise SystemExit(f"no run directories with telemetry.csv under {sweep_dir}")
    runs.sort(key=lambda r: r[0])
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for scale, data, s in runs:
        n, m, followers, _ = dims(data)
        chi = np.sqrt(sum(np.sum(cols(data, f"chi{i}", n) ** 2, axis=1) for i in followers))
        entry = s.get("entry_time_s")
        label = f"s = {scale:g}" + (f" (entry {entry:.2f} s)" if entry is not None else " (no entry)")
        ax.semilogy(data["t"], chi, lw=1.1, label=label)
    s0 = runs[0][2]
    ax.axhline(s0["residual_radius"], color="g", lw=0.8, ls="--", label="residual radius")
    ax.axvline(s0["deadline_s"], color="k", lw=0.8, ls="--", label=r"$T_p$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\|\chi(t)\|$")
    ax.legend(fontsize=7)
    ax.set_title(f"Predefined-time verification under {len(runs)} initial-error scalings — {s0.get('scenario', '')}",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(sweep_dir, "chi_norm_sweep.png"), dpi=110)
    plt.close(fig)


def main(argv):
    if len(argv) != 3 or argv[1] not in ("run", "sweep"):
        print(__doc__, file=sys.stderr)
        return 2
    if argv[1] == "run":
        plot_run(argv[2])
    else:
        plot_sweep(argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
