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
