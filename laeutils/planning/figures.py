"""Planning figures of notebooks 06 and 08 (kept apart from laeutils.plots so that editing a figure does not
rerun the training stages, whose notebook imports laeutils.plots)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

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
        colors = ["C0" if r["seeds"] else ("0.5" if "ground truth" in r["planner"] else "C1") for r in rows]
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
