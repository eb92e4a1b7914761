"""The reconstruction API shared by every method (RecMAE, AE, Kriging, interpolators, planners' rewards).

    rec.reconstruct(observed_dbm, mask) -> dbm
    observed_dbm: [B, T, H, W] dBm, read only where mask is True (other values may be anything, NaN too)
    mask:         [B, H, W] or [B, T, H, W] bool, True = sensed
    dbm:          [B, T, H, W] float32, finite

A reconstructor never sees the ground truth: it only gets the observed values and the mask.
"""
from __future__ import annotations

import numpy as np

from laeutils.masks import expand_time


def validate_inputs(observed_dbm, mask) -> tuple[np.ndarray, np.ndarray]:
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
    if m.shape == (b, h, w):
        m = expand_time(m, t)
    elif m.shape != (b, t, h, w):
        raise ValueError(f"mask must be [B, H, W] = {(b, h, w)} or [B, T, H, W] = {obs.shape}, got {m.shape}")
    sensed_per_frame = m.reshape(b, t, -1).sum(-1)
    if (sensed_per_frame == 0).any():
        bad = np.argwhere(sensed_per_frame == 0)[0].tolist()
        raise ValueError(f"mask is empty (no sensed cell) for sample/frame {bad}")
    if not np.isfinite(obs[m]).all():
        raise ValueError("observed_dbm has NaN or inf at sensed cells")
    return np.where(m, obs, 0.0).astype(np.float32), m


class Reconstructor:
    """Base class: subclasses implement `_reconstruct(observed, mask)` on validated [B, T, H, W] inputs."""

    name = "reconstructor"

    def reconstruct(self, observed_dbm, mask, dtype=np.float32) -> np.ndarray:
        """[B, T, H, W] dBm from the sensed values; dtype=np.float64 keeps full precision for comparisons."""
        obs, m = validate_inputs(observed_dbm, mask)
        out = np.asarray(self._reconstruct(obs, m), dtype=dtype)
        if out.shape != obs.shape or not np.isfinite(out).all():
            raise RuntimeError(f"{self.name} returned shape {out.shape} or non-finite values")
        return out

    def _reconstruct(self, observed: np.ndarray, mask: np.ndarray) -> np.ndarray:
        raise NotImplementedError


def metrics(truth_dbm: np.ndarray, recon_dbm: np.ndarray, mask: np.ndarray) -> dict:
    """MSE (dB², all pixels: the paper's metric), MSE on unsensed pixels, RMSE (dB), NMSE (linear mW)."""
    truth, recon = np.asarray(truth_dbm, np.float64), np.asarray(recon_dbm, np.float64)
    m = np.broadcast_to(mask[:, None] if mask.ndim == 3 else mask, truth.shape)
    err2 = (recon - truth) ** 2
    t_mw, r_mw = 10 ** (truth / 10), 10 ** (recon / 10)
    mse = float(err2.mean())
    return {"mse_db2": mse, "mse_unobserved_db2": float(err2[~m].mean()), "rmse_db": float(np.sqrt(mse)),
            "nmse": float(((r_mw - t_mw) ** 2).sum() / (t_mw**2).sum())}
