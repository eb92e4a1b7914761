"""Planning figures of notebooks 06 and 08 (kept apart from laeutils.plots so that editing a figure does not
rerun the training stages, whose notebook imports laeutils.plots)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, ScalarFormatter

from laeutils.plots import planner_curves


def fig_ex2_1(curves: dict, rows: list[dict], kinds, explore_fraction: float, lr_decay_from: float, episodes: int,
              paper: dict | None = None):
    """Fig. ex2_1: (a) team reward per training episode (mean and band over seeds); (b) cumulative MSE (dB²) per
    planner under each reward reconstructor, ± std as error bars. rows: report.comparison_rows; paper: {planner: dB²}
    drawn as markers in the stage1 panel."""
    fig, axes = plt.subplots(1, 1 + len(kinds), figsize=(5.6 + 4.2 * len(kinds), 4.4), constrained_layout=True,
                             gridspec_kw={"width_ratios": [1.4] + [1] * len(kinds)})
    planner_curves(curves, explore_fraction, lr_decay_from, episodes, ax=axes[0], key="charts_episodic_return")
    axes[0].set_title("(a) training, stage1 reward (training split)", fontsize=9)
    labels = [r["planner"] for r in rows]
    y = np.arange(len(rows))[::-1]
    for ax, kind, letter in zip(axes[1:], kinds, "bcdef"):
        v = np.array([np.nan if r[f"{kind}_db2"] is None else r[f"{kind}_db2"] for r in rows], float)
        e = np.array([0.0 if r[f"{kind}_std"] is None else r[f"{kind}_std"] for r in rows], float)
        colors = ["C0" if r["seeds"] else ("0.5" if "ground truth" in r["planner"] or "Open loop" in r["planner"] else "C1")
                  for r in rows]
        ax.barh(y, v, xerr=e, color=colors, capsize=2)
        for yi, vi in zip(y, v):
            if np.isfinite(vi):
                ax.text(vi, yi, f" {vi:.1f}", va="center", fontsize=6)
        if paper and kind == "stage1":
            py = [yi for yi, r in zip(y, rows) if r["planner"].split(" (trained")[0] in paper and "tuned)" not in r["planner"]]
            pv = [paper[r["planner"].split(" (trained")[0]] for r in rows
                  if r["planner"].split(" (trained")[0] in paper and "tuned)" not in r["planner"]]
            ax.plot(pv, py, "rx", ms=6, label="the paper")
            ax.legend(fontsize=7, loc="lower right")
        ax.set_yticks(y, labels if kind == kinds[0] else [""] * len(y), fontsize=7)
        ax.set(xlabel="cumulative MSE over the slots (dB²), test episodes", xlim=(0, None))
        ax.set_title(f"({letter}) test, reward reconstructor: {kind}", fontsize=9)
    return fig


_MARK = {"madp": ("C0", "o", "MADP (mean ± std over seeds)"), "random": ("C1", "s", "Random"),
         "greedy": ("C2", "^", "Greedy"), "static": ("C4", "v", "Static UAVs"),
         "oracle": ("0.35", "D", "One-step oracle (ground truth)"), "floor": ("k", "_", "Placement floor (ground truth)")}


def fig_ablation(rows: list[dict], sweep: str, curves: dict, kinds, explore_fraction: float, lr_decay_from: float,
                 episodes: int, xlabel: str, paper: dict | None = None):
    """Figs. ex2_2 / ex2_3: (a, b) cumulative MSE (dB², log scale) per configuration of one sweep under each reward
    reconstructor, MADP beside Random, Greedy, Static UAVs, the one-step oracle and the placement floor (the paper's
    MADP as red crosses in the stage1 panel); (c) MADP's team reward per training episode per configuration.
    rows: ablations.ablation_rows; curves: {label: [log rows per seed]}."""
    fig, axes = plt.subplots(1, len(kinds) + 1, figsize=(4.3 * len(kinds) + 5.2, 4.0), constrained_layout=True)
    for ax, kind, letter in zip(axes, kinds, "abcd"):
        rs = [r for r in rows if r["sweep"] == sweep and r["reward_reconstructor"] == kind]
        x = np.arange(len(rs))
        for k, (slug, (color, marker, label)) in enumerate(_MARK.items()):
            y = [r[f"{slug}_db2"] for r in rs]
            err = [r["madp_std"] for r in rs] if slug == "madp" else None
            ax.errorbar(x + (k - 2.5) * 0.06, y, yerr=err, color=color, marker=marker, ms=5 if slug != "floor" else 14,
                        lw=1 if slug in ("madp", "floor") else 0.6, ls="-" if slug in ("madp", "floor") else ":",
                        capsize=2, label=label)
        if paper and kind == "stage1":
            pv = [paper.get(r["value"]) for r in rs]
            ax.plot([xi for xi, v in zip(x, pv) if v is not None], [v for v in pv if v is not None], "rx", ms=8, mew=2,
                    label="MADP in the paper")
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(FuncFormatter(
            lambda v, _, ax=ax: f"{v:g}" if np.divide(*ax.get_ylim()[::-1]) < 10 or f"{v:g}"[0] in "25" else ""))
        ax.set_xticks(x, [r["value"] for r in rs])
        ax.set(xlabel=xlabel, ylabel="cumulative MSE over the slots (dB²)")
        ax.set_title(f"({letter}) test episodes, reward reconstructor: {kind}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=6.5)
    planner_curves(curves, explore_fraction, lr_decay_from, episodes, ax=axes[-1], key="charts_episodic_return")
    axes[-1].set_title(f"({'abcd'[len(kinds)]}) MADP training, by {xlabel.split(' (')[0]}", fontsize=9)
    return fig


def fig_planning_settings(rows: list[dict], kinds):
    """Where planning matters: per setting (one varied at a time; the main one marked *), (top) Random, Greedy, the
    one-step oracle and the placement floor (dB²; the bar from the floor to Random is the room), (bottom) the share
    of the room Greedy and the oracle take, one column per reward reconstructor. rows: ablations.settings_rows."""
    fig, axes = plt.subplots(2, len(kinds), figsize=(4.6 * len(kinds), 6.4), constrained_layout=True, squeeze=False,
                             gridspec_kw={"height_ratios": [1.6, 1]})
    for j, kind in enumerate(kinds):
        rs = [r for r in rows if r["reward_reconstructor"] == kind]
        x = np.arange(len(rs))
        top, bottom = axes[0, j], axes[1, j]
        top.bar(x, [max(r["room_db2"], 0.0) for r in rs], bottom=[r["floor_db2"] for r in rs], color="C1", alpha=0.18,
                label="room (Random − floor)")
        for slug in ("random", "greedy", "oracle", "floor"):
            color, marker, label = _MARK[slug]
            top.plot(x, [r[f"{slug}_db2"] for r in rs], ls="none", color=color, marker=marker,
                     ms=5 if slug != "floor" else 14, label=label)
        for k, (slug, color) in enumerate((("greedy", "C2"), ("oracle", "0.35"))):
            bottom.bar(x + (k - 0.5) * 0.38, [r[f"{slug}_share"] or 0.0 for r in rs], width=0.38, color=color,
                       label=_MARK[slug][2])
        labels = [f"{r['value']}{'*' if r['main'] else ''}" for r in rs]
        groups = list(dict.fromkeys(r["varied"] for r in rs))
        for ax in (top, bottom):
            ax.set_xticks(x, labels, fontsize=7, rotation=30, ha="right")
            for g in groups[1:]:
                ax.axvline(next(i for i, r in enumerate(rs) if r["varied"] == g) - 0.5, color="0.6", lw=0.8)
        top.set_ylim(0, None)
        top.set_title(f"reward reconstructor: {kind}", fontsize=9)
        top.set_ylabel("cumulative MSE (dB²)")
        bottom.set_ylabel("share of the room taken")
        bottom.axhline(0, color="k", lw=0.6)
        bottom.set_xlabel(" | ".join(groups) + "   (* = the main setting)", fontsize=7)
    axes[0, 0].legend(fontsize=6.5)
    axes[1, 0].legend(fontsize=6.5)
    return fig
