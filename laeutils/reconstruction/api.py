"""The reconstruction API shared by every method (RecMAE, AE, Kriging, interpolators, planners' rewards).

    rec.reconstruct(observed_dbm, mask) -> dbm
    observed_dbm: [B, T, H, W] dBm, read only where mask is True (other values may be anything, NaN too)
    mask:         [B, H, W] or [B, T, H, W] bool, True = sensed
    dbm:          [B, T, H, W] float32, finite

A reconstructor never sees the ground truth: it only gets the observed values and the mask.
"""
from __future__ import annotations

import re

import numpy as np

from laeutils.core.progress import bar
from laeutils.reconstruction.masks import expand_time

# Sensed values outside this range (dBm) are rejected: no received power of a phone is above +60 dBm
# (1 kW) or below -200 dBm (far under thermal noise); anything there is a unit or data error.
# Change per reconstructor by setting its `plausible_dbm` attribute.
PLAUSIBLE_DBM = (-200.0, 60.0)


def validate_inputs(observed_dbm, mask, plausible_dbm=PLAUSIBLE_DBM) -> tuple[np.ndarray, np.ndarray]:
    """Check shapes, dtype and values; return (observed [B,T,H,W] float32 with 0 where unsensed, mask [B,T,H,W])."""
    obs = np.asarray(observed_dbm)
    m = np.asarray(mask)
    if obs.ndim != 4:
        raise ValueError(f"observed_dbm must be [B, T, H, W], got shape {obs.shape}")
    if not np.issubdtype(obs.dtype, np.floating):
        raise ValueError(f"observed_dbm must be a float array of dBm, got dtype {obs.dtype}")
    if m.dtype != np.bool_:
        raise ValueError(f"mask must be a bool array (True = sensed), got dtype {m.dtype}")
    b, t, h, w = obs.shape
    if min(obs.shape) == 0:
        raise ValueError(f"observed_dbm has an empty dimension: shape {obs.shape} (B, T, H and W must be >= 1)")
    if m.shape == (b, h, w):
        m = expand_time(m, t)
    elif m.shape != (b, t, h, w):
        raise ValueError(f"mask must be [B, H, W] = {(b, h, w)} or [B, T, H, W] = {obs.shape}, got {m.shape}")
    sensed_per_frame = m.reshape(b, t, -1).sum(-1)
    if (sensed_per_frame == 0).any():
        bad = np.argwhere(sensed_per_frame == 0)[0].tolist()
        raise ValueError(f"mask is empty (no sensed cell) for sample/frame {bad}")
    sensed = obs[m]
    if not np.isfinite(sensed).all():
        raise ValueError("observed_dbm has NaN or inf at sensed cells")
    lo, hi = plausible_dbm
    if sensed.min() < lo or sensed.max() > hi:
        raise ValueError(f"sensed values span {float(sensed.min()):.4g} .. {float(sensed.max()):.4g} dBm, outside the "
                         f"plausible range [{lo:g}, {hi:g}] dBm (laeutils.reconstruction.api.PLAUSIBLE_DBM): "
                         "wrong units (mW, W?) or corrupt data")
    return np.where(m, obs, 0.0).astype(np.float32), m


class Reconstructor:
    """Base class: subclasses implement `_reconstruct(observed, mask)` on validated [B, T, H, W] inputs."""

    name = "reconstructor"
    plausible_dbm = PLAUSIBLE_DBM

    @property
    def slug(self) -> str:
        """A short key for metrics files (`dvc metrics diff`): SLUG if the class sets one, else the name's
        first word, lower case."""
        if getattr(type(self), "SLUG", None):
            return type(self).SLUG
        return re.sub(r"[^a-z0-9]+", "_", self.name.lower().split(" (")[0]).strip("_")

    def reconstruct(self, observed_dbm, mask, dtype=np.float32) -> np.ndarray:
        """[B, T, H, W] dBm from the sensed values; dtype=np.float64 keeps full precision for comparisons."""
        obs, m = validate_inputs(observed_dbm, mask, self.plausible_dbm)
        out = np.asarray(self._reconstruct(obs, m), dtype=dtype)
        if out.shape != obs.shape or not np.isfinite(out).all():
            raise RuntimeError(f"{self.name} returned shape {out.shape} or non-finite values")
        return out

    def _reconstruct(self, observed: np.ndarray, mask: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class PerSlotReconstructor(Reconstructor):
    """Base of the classical methods: `_solve(xy [n, 2] m, z [T', n] dBm, grid [H·W, 2] m) -> [T', H·W]` is
    called once per slot (and per distinct mask within a slot) with the sensed cells' centres and values."""

    progress_min_slots = 50  # show a progress bar for batches at least this long (the test set, not an env step)

    def __init__(self, cell_m: float):
        if not (isinstance(cell_m, (int, float)) and cell_m > 0):
            raise ValueError(f"cell_m={cell_m!r} must be a positive cell size in m")
        self.cell_m = float(cell_m)

    @classmethod
    def from_params(cls, params: dict, **kw) -> "PerSlotReconstructor":
        return cls(params["grid"]["cell_m"], **kw)

    def _reconstruct(self, observed, mask):
        b, t, h, w = observed.shape
        grid = cell_centres_xy((h, w), self.cell_m)
        out = np.empty((b, t, h * w), np.float64)
        for s in bar(range(b), desc=f"{self.name}: slots", disable=b < self.progress_min_slots, leave=False):
            m = mask[s].reshape(t, -1)
            for frames in frames_by_mask(m):
                idx = np.flatnonzero(m[frames[0]])
                z = observed[s].reshape(t, -1)[frames][:, idx].astype(np.float64)
                out[s, frames] = self._solve(grid[idx], z, grid)
        return out.reshape(b, t, h, w)

    def _solve(self, xy, z, grid):
        raise NotImplementedError


def cell_centres_xy(shape: tuple[int, int], cell_m: float) -> np.ndarray:
    """Centres of all H·W cells as [H·W, 2] (x = column, y = row) in m, row-major."""
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w]
    return np.column_stack([(xx.ravel() + 0.5) * cell_m, (yy.ravel() + 0.5) * cell_m])


def frames_by_mask(m: np.ndarray) -> list[np.ndarray]:
    """Group frame indices [T, H·W] that share the same mask (all of them, for the paper's static-in-a-slot masks)."""
    if (m == m[:1]).all():
        return [np.arange(len(m))]
    _, inverse = np.unique(m, axis=0, return_inverse=True)
    return [np.flatnonzero(inverse.ravel() == k) for k in range(inverse.max() + 1)]


def metrics(truth_dbm: np.ndarray, recon_dbm: np.ndarray, mask: np.ndarray, p_max_dbm: float | None = None) -> dict:
    """MSE (dB², all pixels: the paper's metric), MSE on unsensed pixels, RMSE (dB), NMSE (linear mW).

    With p_max_dbm (the strongest physically possible received power, `ChannelModel.strongest_power_dbm`):
    also the fraction of reconstructed cells above it, `above_p_max_frac` — an extrapolation no channel
    can produce (nothing is clipped: the error counts in full)."""
    truth, recon = np.asarray(truth_dbm, np.float64), np.asarray(recon_dbm, np.float64)
    m = np.broadcast_to(mask[:, None] if mask.ndim == 3 else mask, truth.shape)
    err2 = (recon - truth) ** 2
    t_mw, r_mw = 10 ** (truth / 10), 10 ** (recon / 10)
    mse = float(err2.mean())
    out = {"mse_db2": mse, "mse_unobserved_db2": float(err2[~m].mean()) if (~m).any() else 0.0,
           "rmse_db": float(np.sqrt(mse)), "nmse": float(((r_mw - t_mw) ** 2).sum() / (t_mw**2).sum())}
    if p_max_dbm is not None:
        out["above_p_max_frac"] = float((recon > p_max_dbm).mean())
    return out
