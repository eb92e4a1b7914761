"""Figures shared by the notebooks. Each function draws on the axes it is given and returns them."""
from __future__ import annotations

import io

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from laeutils.core import names

DBM_CMAP = "viridis"
ERR_CMAP = "magma"
INLINE_DPI = 60  # figures shown in the notebooks (saved files use reporting.files.save_figure's dpi): small notebooks


def show_compact(fig, width_px: int = 1100, quality: int = 80) -> None:
    """Show a large, dense figure in the notebook as a JPEG `width_px` wide and close it: its inline PNG
    would weigh megabytes (the full-resolution PNG/PDF are saved by reporting.files.save_figure)."""
    from IPython.display import Image, display

    buf = io.BytesIO()
    fig.savefig(buf, format="jpg", dpi=width_px / fig.get_size_inches()[0], pil_kwargs={"quality": quality})
    plt.close(fig)
    display(Image(data=buf.getvalue(), format="jpeg"))


def setup() -> None:
    """Matplotlib defaults for the notebooks: modest inline resolution, readable fonts."""
    plt.rcParams.update({"figure.dpi": INLINE_DPI, "savefig.dpi": 120, "font.size": 9})


def power_map(ax, pmap_dbm, area_m: float, vmin=None, vmax=None, title: str = "", colorbar: bool = True,
              cmap: str = DBM_CMAP, label: str = "dBm"):
    """A [H, W] map with row 0 at y = 0 (bottom), axes in m."""
    im = ax.imshow(pmap_dbm, origin="lower", extent=(0, area_m, 0, area_m), vmin=vmin, vmax=vmax, cmap=cmap)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    if colorbar:
        plt.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label=label)
    return im


def ue_markers(ax, ue_xy, **kw):
    """UE positions [N, 2] in m (NaN rows skipped) as white crosses."""
    ok = ~np.isnan(ue_xy[:, 0])
    ax.scatter(ue_xy[ok, 0], ue_xy[ok, 1], marker="x", c="w", s=30, linewidths=1.5, **kw)


def roads(ax, area_m: float, width_m: float):
    """Outline of the two crossing roads."""
    c, h = area_m / 2, width_m / 2
    for lo in (c - h, c + h):
        ax.axhline(lo, color="0.6", lw=0.6, ls="--")
        ax.axvline(lo, color="0.6", lw=0.6, ls="--")
    ax.set_xlim(0, area_m)
    ax.set_ylim(0, area_m)
    ax.set_aspect("equal")


def grid_of_maps(maps, titles, area_m: float, ncols: int, vmin=None, vmax=None, size: float = 2.6, cmap=DBM_CMAP,
                 label="dBm"):
    """A figure of maps [K, H, W] with one shared colour scale; returns (fig, axes)."""
    k = len(maps)
    nrows = int(np.ceil(k / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(size * ncols + 0.8, size * nrows), squeeze=False,
                             constrained_layout=True)
    vmin = np.min(maps) if vmin is None else vmin
    vmax = np.max(maps) if vmax is None else vmax
    for ax, m, t in zip(axes.flat, maps, titles):
        im = power_map(ax, m, area_m, vmin, vmax, t, colorbar=False, cmap=cmap)
    for ax in list(axes.flat)[k:]:
        ax.axis("off")
    fig.colorbar(im, ax=axes, shrink=0.8, label=label)
    return fig, axes


def reconstruction_panel(truth, mask, recon, area_m: float, frames=(0, 5, 10, 15), title: str = ""):
    """Rows: ground truth, sensed cells, reconstruction, |error|; columns: frames of one slot.

    truth, recon: [T, H, W] dBm; mask: [H, W] bool.
    """
    frames = [f for f in frames if f < len(truth)]
    fig, axes = plt.subplots(4, len(frames), figsize=(2.5 * len(frames) + 1.2, 9.6), squeeze=False,
                             constrained_layout=True)
    vmin, vmax = float(truth.min()), float(truth.max())
    err = np.abs(recon - truth)
    for j, t in enumerate(frames):
        observed = np.where(mask, truth[t], np.nan)
        im0 = power_map(axes[0, j], truth[t], area_m, vmin, vmax, f"truth, frame {t + 1}", colorbar=False)
        power_map(axes[1, j], observed, area_m, vmin, vmax, f"sensed ({mask.mean():.0%})", colorbar=False)
        power_map(axes[2, j], recon[t], area_m, vmin, vmax, "reconstruction", colorbar=False)
        im3 = power_map(axes[3, j], err[t], area_m, 0, float(err.max()), f"|error|, frame MSE {np.mean(err[t]**2):.2f} dB²",
                        colorbar=False, cmap=ERR_CMAP)
    fig.colorbar(im0, ax=axes[:3, :], shrink=0.6, label="dBm")
    fig.colorbar(im3, ax=axes[3, :], shrink=0.9, label="dB")
    if title:
        fig.suptitle(title)
    return fig


METRIC_WORDS = {"loss": "training loss (MSE, normalised units)",
                "mse_unobserved_db2": "training MSE on unsensed cells (dB²)",
                "tps_mse_unobserved_db2": "the spline's MSE on the same cells (dB²)"}


def training_curve(history: list[dict], keys=("loss",), title: str = ""):
    """Per-epoch curves on the training split from `training.fit`'s history (log scale), the metric named in words."""
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.2), squeeze=False, constrained_layout=True)
    epochs = [h["epoch"] for h in history]
    for ax, k in zip(axes.flat, keys):
        ax.plot(epochs, [h[k] for h in history], "o-", ms=2)
        ax.set(xlabel="epoch", ylabel=METRIC_WORDS.get(k, k), yscale="log")
    if title:
        fig.suptitle(f"{title} (training split)", fontsize=10)
    return fig


def slots_comparison(truth, recons: dict, mask, area_m: float, title: str = "", err_percentile: float = 99.0):
    """Fig. ex1: columns = slots 1..S; rows = truth with the sensors, then per method its map and |error|.

    truth: [S, H, W] dBm (one frame per slot); recons: name -> [S, H, W]; mask: [S, H, W] bool.
    The error colour scale ends at the `err_percentile` percentile of all methods' errors (larger errors
    saturate), so one method's hotspot does not darken the others' panels. Each error panel prints the MSE of
    the frame it shows (dB², over all cells of that frame), not the slot's.
    """
    s = len(truth)
    nrows = 1 + 2 * len(recons)
    fig, axes = plt.subplots(nrows, s, figsize=(1.7 * s + 1.4, 1.75 * nrows), squeeze=False, constrained_layout=True)
    vmin, vmax = float(truth.min()), float(truth.max())
    errs = {n: np.abs(r - truth) for n, r in recons.items()}
    emax = float(np.percentile(np.concatenate([e.ravel() for e in errs.values()]), err_percentile)) if errs else 1.0
    ext = (0, area_m, 0, area_m)
    cell = area_m / truth.shape[-1]
    for j in range(s):
        im = axes[0, j].imshow(truth[j], origin="lower", extent=ext, vmin=vmin, vmax=vmax, cmap=DBM_CMAP)
        yy, xx = np.nonzero(mask[j])
        axes[0, j].scatter((xx + 0.5) * cell, (yy + 0.5) * cell, s=1, c="w", marker=".")
        axes[0, j].set_title(f"slot {j + 1}", fontsize=8)
        for i, (name, rec) in enumerate(recons.items()):
            axes[1 + 2 * i, j].imshow(rec[j], origin="lower", extent=ext, vmin=vmin, vmax=vmax, cmap=DBM_CMAP)
            ime = axes[2 + 2 * i, j].imshow(errs[name][j], origin="lower", extent=ext, vmin=0, vmax=emax, cmap=ERR_CMAP)
            axes[2 + 2 * i, j].text(0.03, 0.04, f"frame MSE\n{np.mean(errs[name][j] ** 2):.2f} dB²",
                                    transform=axes[2 + 2 * i, j].transAxes,
                                    fontsize=8, color="k", bbox={"facecolor": "w", "alpha": 0.8, "pad": 1, "lw": 0})
    labels = ["truth + sensors"] + [x for n in recons for x in (n, f"|error| {n}")]
    for i, lab in enumerate(labels):
        axes[i, 0].set_ylabel(lab, fontsize=8)
    for ax in axes.flat:
        ax.set_xticks([0, area_m / 2, area_m])
        ax.set_yticks([0, area_m / 2, area_m])
        ax.tick_params(labelsize=7, length=2)
    for ax in axes[-1]:
        ax.set_xlabel("x (m)", fontsize=8)
    # interleaved rows: the dBm scale goes to the right, the error scale below, so they never overlap
    fig.colorbar(im, ax=axes, location="right", shrink=0.4, label="received power (dBm)")
    if recons:
        fig.colorbar(ime, ax=axes, location="bottom", shrink=0.4, aspect=40, extend="max",
                     label=f"|error| (dB); scale ends at the {err_percentile:g}th percentile of all errors ({emax:.1f} dB)")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def shown_slots(n_slots: int, k: int = 4) -> list[int]:
    """Up to k slots (0-based) spread evenly from the first to the last: [0, 3, 6, 9] of 10 slots, every slot of 3."""
    if n_slots < 1 or k < 1:
        raise ValueError(f"n_slots={n_slots!r} and k={k!r} must be integers >= 1")
    return sorted({int(round(x)) for x in np.linspace(0, n_slots - 1, min(k, n_slots))})


def trajectory_panel(truth, recons, trajectory, errors, static_cells, area_m: float, cell_m: float, shown,
                     planner: str = "", reconstructor: str = ""):
    """Truth (top) and reconstruction (bottom) of the slots in `shown` (0-based; labelled 1-based), with each
    UAV's path so far, the static sensors and a legend.

    truth, recons: [n_T, H, W] dBm (one frame per slot); trajectory: [n_T, M, 2] (row, col) cells;
    errors: [n_T] dB²; static_cells: [M_s, 2] (row, col).
    """
    fig, axes = plt.subplots(2, len(shown), figsize=(3 * len(shown) + 1, 6.4), squeeze=False, constrained_layout=True)
    vmin, vmax = float(np.min(truth)), float(np.max(truth))
    for j, t in enumerate(shown):
        for i, img in enumerate((truth[t], recons[t])):
            ax = axes[i, j]
            title = f"truth, slot {t + 1}" if i == 0 else f"reconstruction, slot {t + 1}\nE = {errors[t]:.1f} dB²"
            im = power_map(ax, img, area_m, vmin, vmax, title, colorbar=False)
            for m in range(trajectory.shape[1]):
                path = (trajectory[: t + 1, m, ::-1] + 0.5) * cell_m  # (row, col) -> (x, y) in m
                ax.plot(path[:, 0], path[:, 1], "w-", lw=1)
                ax.plot(*path[-1], "wo", ms=3, mec="k", mew=0.5)
            if len(static_cells):
                ax.plot((static_cells[:, 1] + 0.5) * cell_m, (static_cells[:, 0] + 0.5) * cell_m, "k+", ms=4)
    handles = [Line2D([], [], color="w", marker="o", mec="k", mew=0.5, ls="-", label="UAV path and position"),
               Line2D([], [], color="k", marker="+", ls="", label="static sensor")]
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8, facecolor="0.85")
    fig.colorbar(im, ax=axes, shrink=0.7, label="received power (dBm), first frame of each slot")
    if planner or reconstructor:
        fig.suptitle(f"planner: {planner}; reward reconstructor: {reconstructor}", fontsize=10)
    return fig


def per_slot_errors(runs: dict, kinds, planners, n_slots: int):
    """E_t per slot (mean over episodes and repeats) per planner, one panel per reward reconstructor,
    on one y-axis from 0, so small differences look small. runs[(kind, planner)] = evaluate_planner's dict
    (a planner missing under a reconstructor is left out of that panel)."""
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.6 * len(kinds), 3.8), squeeze=False, sharey=True,
                             constrained_layout=True)
    handles = {}
    for ax, kind in zip(axes.flat, kinds):
        for planner in (p for p in planners if (kind, p) in runs):
            err = runs[(kind, planner)]["per_slot_mse"].mean(axis=(0, 1))
            (line,) = ax.plot(np.arange(1, n_slots + 1), err, "o-", ms=3, label=planner,
                              color=names.colour_of(planner))
            handles.setdefault(planner, line)
        ax.set(xlabel="slot", title=f"reward reconstructor: {kind}", ylim=(0, None))
        ax.set_xticks(np.arange(1, n_slots + 1))
    axes[0, 0].set_ylabel("reconstruction error $E_t$ (dB²)")
    fig.legend(handles.values(), handles.keys(), loc="outside lower center", ncol=min(len(handles), 4), fontsize=7)
    return fig


def planner_curves(curves: dict, explore_fraction: float, lr_decay_from: float, episodes: int, ax=None,
                   key: str = "charts/episodic_return", window: int = 5):
    """Team reward per training episode: {label: [log rows of one or more seeds]} -> mean line and min–max band
    over the seeds (a running mean over `window` iterations), the exploration and learning-rate phases shaded."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5.6, 3.4), constrained_layout=True)
    ax.axvspan(0, explore_fraction * episodes, color="0.92", lw=0)
    ax.axvspan(lr_decay_from * episodes, episodes, color="0.85", lw=0)
    for label, seeds in curves.items():
        x = np.array([r["episodes"] for r in seeds[0]])
        y = np.array([[r[key] for r in log] for log in seeds])
        k = np.ones(min(window, y.shape[1])) / min(window, y.shape[1])
        y = np.array([np.convolve(v, k, mode="valid") for v in y])
        x = x[len(x) - y.shape[1]:]
        spread = f"mean of {len(seeds)} seeds, band min–max" if len(seeds) > 1 else "1 seed"
        (line,) = ax.plot(x, y.mean(axis=0), lw=1.2, label=f"{label} ({spread})",
                          color=names.colour_of(label))
        if len(seeds) > 1:
            ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=line.get_color(), alpha=0.2, lw=0)
    ymin, ymax = ax.get_ylim()
    ax.text(explore_fraction * episodes / 2, ymin + 0.02 * (ymax - ymin), "exploration\ndecays", ha="center",
            va="bottom", fontsize=7)
    ax.text((lr_decay_from + 1) * episodes / 2, ymin + 0.02 * (ymax - ymin), "learning rate\ndecays", ha="center", va="bottom",
            fontsize=7)
    ax.set(xlabel="training episode", ylabel="team reward per episode (dB²)\nΣ over the moves of 30 − E_t")
    ax.legend(fontsize=7)
    return ax
