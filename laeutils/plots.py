"""Figures shared by the notebooks. Each function draws on the axes it is given and returns them."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

DBM_CMAP = "viridis"
ERR_CMAP = "magma"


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
        im0 = power_map(axes[0, j], truth[t], area_m, vmin, vmax, f"truth, frame {t}", colorbar=False)
        power_map(axes[1, j], observed, area_m, vmin, vmax, f"sensed ({mask.mean():.0%})", colorbar=False)
        power_map(axes[2, j], recon[t], area_m, vmin, vmax, "reconstruction", colorbar=False)
        im3 = power_map(axes[3, j], err[t], area_m, 0, float(err.max()), f"|error|, MSE {np.mean(err[t]**2):.2f} dB²",
                        colorbar=False, cmap=ERR_CMAP)
    fig.colorbar(im0, ax=axes[:3, :], shrink=0.6, label="dBm")
    fig.colorbar(im3, ax=axes[3, :], shrink=0.9, label="dB")
    if title:
        fig.suptitle(title)
    return fig


def training_curve(history: list[dict], keys=("loss",), title: str = ""):
    """Per-epoch curves from `training.fit`'s history (log scale)."""
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.2), squeeze=False, constrained_layout=True)
    epochs = [h["epoch"] for h in history]
    for ax, k in zip(axes.flat, keys):
        ax.plot(epochs, [h[k] for h in history])
        ax.set(xlabel="epoch", ylabel=k, yscale="log", title=title)
    return fig


def slots_comparison(truth, recons: dict, mask, area_m: float, title: str = ""):
    """Fig. ex1: columns = slots; rows = truth, then per method its map and |error|.

    truth: [S, H, W] dBm (one frame per slot); recons: name -> [S, H, W]; mask: [S, H, W] bool.
    """
    s = len(truth)
    nrows = 1 + 2 * len(recons)
    fig, axes = plt.subplots(nrows, s, figsize=(1.7 * s + 1.2, 1.75 * nrows), squeeze=False, constrained_layout=True)
    vmin, vmax = float(truth.min()), float(truth.max())
    emax = max(float(np.abs(r - truth).max()) for r in recons.values())
    for j in range(s):
        im = axes[0, j].imshow(truth[j], origin="lower", vmin=vmin, vmax=vmax, cmap=DBM_CMAP)
        yy, xx = np.nonzero(mask[j])
        axes[0, j].scatter(xx, yy, s=1, c="w", marker=".")
        axes[0, j].set_title(f"slot {j + 1}", fontsize=8)
        for i, (name, rec) in enumerate(recons.items()):
            axes[1 + 2 * i, j].imshow(rec[j], origin="lower", vmin=vmin, vmax=vmax, cmap=DBM_CMAP)
            err = np.abs(rec[j] - truth[j])
            ime = axes[2 + 2 * i, j].imshow(err, origin="lower", vmin=0, vmax=emax, cmap=ERR_CMAP)
            axes[2 + 2 * i, j].set_title(f"{np.mean(err**2):.2f} dB²", fontsize=7)
    labels = ["truth + sensors"] + [x for n in recons for x in (n, f"|error| {n}")]
    for i, lab in enumerate(labels):
        axes[i, 0].set_ylabel(lab, fontsize=8)
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    # interleaved rows: the dBm scale goes to the right, the error scale below, so they never overlap
    fig.colorbar(im, ax=axes, location="right", shrink=0.4, label="dBm")
    if recons:
        fig.colorbar(ime, ax=axes, location="bottom", shrink=0.4, aspect=40, label="|error| (dB)")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def trajectory_panel(truth, recons, trajectory, errors, static_cells, area_m: float, cell_m: float, shown):
    """Truth (top) and reconstruction (bottom) of the slots in `shown`, with each UAV's path so far.

    truth, recons: [n_T, H, W] dBm (one frame per slot); trajectory: [n_T, M, 2] (row, col) cells;
    errors: [n_T] dB²; static_cells: [M_s, 2] (row, col).
    """
    fig, axes = plt.subplots(2, len(shown), figsize=(3 * len(shown) + 1, 6), squeeze=False, constrained_layout=True)
    vmin, vmax = float(np.min(truth)), float(np.max(truth))
    for j, t in enumerate(shown):
        for i, img in enumerate((truth[t], recons[t])):
            ax = axes[i, j]
            title = f"truth, slot {t + 1}" if i == 0 else f"reconstruction, slot {t + 1}, E = {errors[t]:.1f} dB²"
            im = power_map(ax, img, area_m, vmin, vmax, title, colorbar=False)
            for m in range(trajectory.shape[1]):
                path = (trajectory[: t + 1, m, ::-1] + 0.5) * cell_m  # (row, col) -> (x, y) in m
                ax.plot(path[:, 0], path[:, 1], "w-", lw=1)
                ax.plot(*path[-1], "wo", ms=3)
            ax.plot((static_cells[:, 1] + 0.5) * cell_m, (static_cells[:, 0] + 0.5) * cell_m, "k+", ms=4)
    fig.colorbar(im, ax=axes, shrink=0.7, label="dBm")
    return fig
