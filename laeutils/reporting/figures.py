"""The paper's figures of stage 2 (Figs. ex2_1, ex2_2, ex2_3; notebooks 08-10) and the studies' (11, 12). Apart
from laeutils.reporting.plots (maps and training curves, which the training notebooks draw), so that editing a figure here
never reruns a training stage."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, ScalarFormatter

from laeutils.core import names
from laeutils.reporting.plots import planner_curves

_KIND_MARKER = {"learned": "o", "heuristic": "s", "yardstick": "D"}  # colour: the planner's (laeutils.core.names)


def _row_kind(row: dict) -> str:
    """learned (trained over seeds), yardstick (ground truth or open loop: not a planner) or heuristic."""
    if row["seeds"]:
        return "learned"
    return "yardstick" if "ground truth" in row["planner"] or "Open loop" in row["planner"] else "heuristic"


def fig_ex2_1(curves: dict, rows: list[dict], kinds, explore_fraction: float, lr_decay_from: float, episodes: int,
              paper: dict | None = None):
    """Fig. ex2_1: (a) team reward per training episode (mean and band over seeds); (b, c, ...) cumulative MSE (dB²)
    per planner under each reward reconstructor, a dot with ± std over seeds as whiskers, coloured by kind (learned,
    heuristic, yardstick). The MSE axes fit the data and do not start at 0 (dots, not bars, so no length is read as
    a value). rows: report.comparison_rows; paper: {planner: dB²} drawn as crosses in the stage1 panel."""
    fig, axes = plt.subplots(1, 1 + len(kinds), figsize=(5.6 + 4.6 * len(kinds), 5.6), constrained_layout=True,
                             gridspec_kw={"width_ratios": [1.4] + [1] * len(kinds)})
    planner_curves(curves, explore_fraction, lr_decay_from, episodes, ax=axes[0], key="charts_episodic_return")
    # below the axes, so that it hides neither the curves nor the phase labels at the bottom of the panel
    axes[0].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    axes[0].set_title("(a) training, stage1 reward (training split)", fontsize=9)
    labels = [r["planner"] for r in rows]
    y = np.arange(len(rows))[::-1]
    colours = [names.colour_of(r["planner"], "0.5") for r in rows]
    markers = [_KIND_MARKER[_row_kind(r)] for r in rows]
    for ax, kind, letter in zip(axes[1:], kinds, "bcdef"):
        v = np.array([np.nan if r[f"{kind}_db2"] is None else r[f"{kind}_db2"] for r in rows], float)
        e = np.array([0.0 if r[f"{kind}_std"] is None else r[f"{kind}_std"] for r in rows], float)
        ax.hlines(y, np.nan_to_num(v - e, nan=0.0), np.nan_to_num(v + e, nan=0.0), colors=colours, lw=1.5)
        for vi, yi, c, m in zip(v, y, colours, markers):
            ax.scatter([vi], [yi], c=[c], marker=m, s=28, zorder=3)
        lo, hi = np.nanmin(v - e), np.nanmax(v + e)
        pad = 0.06 * (hi - lo if hi > lo else max(hi, 1.0))
        for yi, vi, ei in zip(y, v, e):
            if np.isfinite(vi):  # the value beside the end of its whisker, never on it
                ax.text(vi + ei + 0.25 * pad, yi + 0.18, f"{vi:.1f}", va="bottom", ha="left", fontsize=6)
        if paper and kind == "stage1":
            py = [yi for yi, r in zip(y, rows) if r["planner"].split(" (trained")[0] in paper and "tuned)" not in r["planner"]]
            pv = [paper[r["planner"].split(" (trained")[0]] for r in rows
                  if r["planner"].split(" (trained")[0] in paper and "tuned)" not in r["planner"]]
            ax.plot(pv, py, ls="none", color=names.PAPER_MARK[0], marker=names.PAPER_MARK[1], ms=7, mew=2,
                    label="the paper")
            lo, hi = min(lo, min(pv, default=lo)), max(hi, max(pv, default=hi))
            pad = 0.06 * (hi - lo if hi > lo else max(hi, 1.0))  # so that the paper's crosses sit inside the axes
        ax.set_xlim(lo - 2 * pad, hi + 3 * pad)
        ax.set_yticks(y, labels if kind == kinds[0] else [""] * len(y), fontsize=7)
        ax.set_xlabel("cumulative MSE over the slots (dB²),\ntest episodes (axis fitted to the data, not from 0)",
                      fontsize=8)
        ax.set_title(f"({letter}) test, reward reconstructor: {kind}", fontsize=9)
        ax.grid(alpha=0.3, axis="x")
    handles = [Line2D([], [], color="0.4", marker=m, ls="-", label=k) for k, m in _KIND_MARKER.items()]
    if paper:
        handles.append(Line2D([], [], color=names.PAPER_MARK[0], marker=names.PAPER_MARK[1], ls="none", mew=2,
                              label="the paper"))
    # below the axes, as (a)'s: inside, it hid the yardsticks' dots at the bottom of the panel
    axes[1].legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False,
                   title="marker: kind; colour: planner (as in (a));\nwhiskers: ± std over seeds", title_fontsize=7)
    return fig


def _seed_label(rows: list[dict]) -> str:
    """MADP's legend label from the seeds the rows really hold (never "± std" over one seed)."""
    seeds = sorted({r["seeds"] for r in rows if r.get("seeds")})
    if not seeds or seeds == [1]:
        return "MADP (1 seed)"
    n = str(seeds[0]) if len(seeds) == 1 else f"{seeds[0]}–{seeds[-1]}"
    return f"MADP (mean ± std over {n} seeds)"


_MARK = {s: (names.COLOURS[s], m, names.PLANNERS[s]) for s, m in
         (("madp", "o"), ("random", "s"), ("greedy", "^"), ("static", "v"), ("oracle", "D"))}
_MARK["floor"] = (names.COLOURS["floor"], "_", names.PLANNERS["floor"] + "; the best its search found, not a bound")


def fig_ablation(rows: list[dict], sweep: str, curves: dict, kinds, explore_fraction: float, lr_decay_from: float,
                 episodes: int, xlabel: str, paper: dict | None = None):
    """Figs. ex2_2 / ex2_3: (a, b) cumulative MSE (dB², log scale) per configuration of one sweep under each reward
    reconstructor, MADP beside Random, Greedy, Static UAVs, the one-step oracle and the placement floor (those of
    ablations.yardsticks; the paper's
    MADP as red crosses in the stage1 panel); (c) MADP's team reward per training episode per configuration.
    rows: ablations.ablation_rows; curves: {label: [log rows per seed]}."""
    fig, axes = plt.subplots(1, len(kinds) + 1, figsize=(4.3 * len(kinds) + 5.2, 4.5), constrained_layout=True)
    for ax, kind, letter in zip(axes, kinds, "abcd"):
        rs = [r for r in rows if r["sweep"] == sweep and r["reward_reconstructor"] == kind]
        x = np.arange(len(rs))
        for k, (slug, (color, marker, label)) in enumerate(_MARK.items()):
            y = [r[f"{slug}_db2"] for r in rs]
            if all(v is None for v in y):  # a yardstick this profile does not evaluate (ablations.yardsticks)
                continue
            err = [r["madp_std"] for r in rs] if slug == "madp" else None
            ax.errorbar(x + (k - 2.5) * 0.06, y, yerr=err, color=color, marker=marker, ms=5 if slug != "floor" else 14,
                        lw=1 if slug in ("madp", "floor") else 0.6, ls="-" if slug in ("madp", "floor") else ":",
                        capsize=2, label=_seed_label(rs) if slug == "madp" else label)
        if paper and kind == "stage1":
            pv = [paper.get(r["value"]) for r in rs]
            ax.plot([xi for xi, v in zip(x, pv) if v is not None], [v for v in pv if v is not None], ls="none",
                    color=names.PAPER_MARK[0], marker=names.PAPER_MARK[1], ms=8, mew=2, label="MADP in the paper")
        ax.set_yscale("log")
        _span_at_least(ax, 2.0)
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(FuncFormatter(
            lambda v, _, ax=ax: f"{v:g}" if np.divide(*ax.get_ylim()[::-1]) < 10 or f"{v:g}"[0] in "25" else ""))
        ax.set_xticks(x, [r["value"] for r in rs])
        ax.set(xlabel=xlabel, ylabel="cumulative MSE over the slots (dB²)")
        ax.set_title(f"({letter}) test episodes, reward reconstructor: {kind}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower left", ncol=4, fontsize=7)  # off the data
    planner_curves(curves, explore_fraction, lr_decay_from, episodes, ax=axes[-1], key="charts_episodic_return")
    axes[-1].set_title(f"({'abcd'[len(kinds)]}) MADP training, by {xlabel.split(' (')[0]}", fontsize=9)
    return fig


def _span_at_least(ax, factor: float) -> None:
    """Widen a log y axis about its geometric centre to span at least `factor` (max/min), so that a difference of
    a few per cent never fills the panel (the trap of a 33.5–37 axis)."""
    lo, hi = ax.get_ylim()
    if hi / lo < factor:
        mid, half = np.sqrt(lo * hi), np.sqrt(factor)
        ax.set_ylim(mid / half, mid * half)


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
        for k, (slug, color) in enumerate((s, names.COLOURS[s]) for s in ("greedy", "oracle")):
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


def fig_recmae_scaling(rows: list[dict], laws: dict, extrapolate_to: int, references: dict[str, dict[float, float]],
           paper: dict[float, float] | None = None, seed: int = 0, fit_from: int | None = None,
           held: list[dict] | None = None, long: list[dict] | None = None, refit: dict | None = None,
           long_width: int | None = None):
    """One panel per ρ: test MSE (dB²) against epochs, log-log; points per width, the fitted power laws drawn
    solid over the budgets they were fitted on (E ≥ fit_from) and dashed out to `extrapolate_to` (with their
    bands), references as lines; `held` (held_out's rows) as stars; `long` (scaling.long_run_rows) as diamonds,
    hollow for a snapshot on the way, filled for the finished run, and `refit` (its laws) at `long_width` dotted."""
    rhos = sorted({r["rho"] for r in rows}, reverse=True)
    widths = sorted({r["embed_dim"] for r in rows})
    fig, axes = plt.subplots(1, len(rhos), figsize=(4.2 * len(rhos), 3.8), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, rho in zip(axes[0], rhos):
        for i, d in enumerate(widths):
            pts = sorted((r["epochs"], r["mse_db2"]) for r in rows if r["embed_dim"] == d and r["rho"] == rho)
            e, m = np.array(pts).T
            c = colours[i % len(colours)]
            ax.plot(e, m, "o", color=c, label=f"D = {d}")
            law = laws[(d, rho)]
            inside = np.geomspace(max(e.min(), fit_from or e.min()), e.max(), 50)
            outside = np.geomspace(e.max(), extrapolate_to, 50)
            ax.plot(inside, law(inside), "-", color=c, lw=1)
            ax.plot(outside, law(outside), "--", color=c, lw=1)
            lo, hi = law.band(outside, seed=seed)
            ax.fill_between(outside, lo, hi, color=c, alpha=0.15, lw=0)
        for j, (name, levels) in enumerate(references.items()):
            ax.axhline(levels[rho], color="0.3", ls=(":", "-.", "--")[j % 3], lw=1, label=name)
        for h in held or ():
            if h["rho"] == rho:
                ax.plot([h["epochs"]], [h["measured_db2"]], "*", color="black", ms=11, label="Table II RecMAE (held out)")
        for r in long or ():
            if r["rho"] == rho:
                what = "finished" if r["finished"] else "on its way"
                ax.plot([r["epochs"]], [r["mse_db2"]], "D", ms=7, color="black", mfc="black" if r["finished"] else "none",
                        label=f"long run ({r['of_epochs']} epochs), {what}")
        if refit and long_width is not None and (long_width, rho) in refit:
            grid = np.geomspace(fit_from or 1, extrapolate_to, 80)
            ax.plot(grid, refit[(long_width, rho)](grid), ":", color="black", lw=1.2, label="fit with the long run")
        if paper and rho in paper:
            ax.plot([extrapolate_to], [paper[rho]], names.PAPER_MARK[1], color=names.PAPER_MARK[0], ms=8, mew=2,
                    label="paper's RecMAE")
        ax.set(xscale="log", yscale="log", xlabel="training epochs", title=f"ρ = {rho:.0%}")
    axes[0][0].set_ylabel("test MSE (dB²)")
    handles, labels = axes[0][-1].get_legend_handles_labels()
    unique = dict(zip(labels, handles))  # one entry per label (the long run's two snapshots share theirs)
    axes[0][-1].legend(unique.values(), unique.keys(), fontsize=7, loc="upper right")
    fig.suptitle("RecMAE test MSE against training epochs (dashed: power-law extrapolation, 95 % band)")
    fig.tight_layout()
    return fig


def fig_training_seeds(rows: list[dict], spread_rows: list[dict], references: dict[str, dict[float, float]]):
    """One panel per ρ: every training seed's MSE (dots) and the mean ± std over seeds (bar) per model, with the
    classical references as lines (log scale)."""
    rhos = sorted({r["rho"] for r in spread_rows}, reverse=True)
    methods = list(dict.fromkeys(r["method"] for r in spread_rows))
    fig, axes = plt.subplots(1, len(rhos), figsize=(3.6 * len(rhos), 3.6), squeeze=False)
    for ax, rho in zip(axes[0], rhos):
        for i, m in enumerate(methods):
            per_seed = {}
            for r in rows:
                if r["method"] == m and r["rho"] == rho:
                    per_seed.setdefault(r["training_seed"], []).append(r["mse_db2"])
            ax.plot([i] * len(per_seed), [np.mean(v) for v in per_seed.values()], "o", ms=4, color="0.5")
            s = next(x for x in spread_rows if x["method"] == m and x["rho"] == rho)
            ax.errorbar([i + 0.15], [s["mse_db2"]], yerr=[s["training_seed_std"]], fmt="s", color="C0", capsize=3)
        for j, (name, levels) in enumerate(references.items()):
            ax.axhline(levels[rho], color=f"C{j + 1}", ls="--", lw=1, label=name)
        ax.set(yscale="log", xticks=range(len(methods)), title=f"ρ = {rho:.0%}")
        ax.set_xticklabels([m.replace(" (ours)", "") for m in methods], rotation=20)
    axes[0][0].set_ylabel("test MSE (dB²)")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle("Training-seed spread: each seed (grey), mean ± std over seeds (blue)")
    fig.tight_layout()
    return fig
