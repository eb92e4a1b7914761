"""Ordinary kriging with an exponential variogram fitted per slot, two ways that must agree.

* `PyKrigeReconstructor`: the reference, pykrige `OrdinaryKriging` frame by frame (what the paper ran,
  ~10⁴ s for its test set).
* `KrigingReconstructor`: the same estimator, batched. Sensors do not move within a slot, so the
  kriging system is factored once per slot and solved for all T frames at once. The prediction
  Z W with weights W = A⁻¹ B is computed in its dual form ((A⁻¹ [Z, 0]ᵀ)ᵀ B, A symmetric): T
  right-hand sides instead of H·W, then one [T, n+1] @ [n+1, H·W] product.

Variogram (pykrige's exponential form): γ(h) = psill·(1 − exp(−3h / range)) + nugget, fitted by
weighted least squares to the empirical semivariogram of the slot's sensed values pooled over its
frames. As in pykrige, the system uses −γ with a zero diagonal, and γ = 0 at a prediction cell that
is a sensor, so kriging is exact at sensed cells.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.optimize import least_squares
from scipy.spatial.distance import cdist

from laeutils.reconstruction.api import PerSlotReconstructor


def exponential_variogram(vparams, h):
    """γ(h) with vparams = [psill, range, nugget] (pykrige's exponential model)."""
    psill, rng, nugget = vparams
    return psill * (1.0 - np.exp(-3.0 * np.asarray(h) / rng)) + nugget


def empirical_semivariogram(xy: np.ndarray, z: np.ndarray, n_lags: int = 15, max_lag: float | None = None):
    """Semivariance of values z [T, n] at points xy [n, 2], pooled over T: (lag centres, γ, pair counts)."""
    i, j = np.triu_indices(len(xy), k=1)
    d = np.hypot(*(xy[i] - xy[j]).T)
    g = 0.5 * ((z[:, i] - z[:, j]) ** 2).mean(axis=0)
    max_lag = max_lag or d.max() / 2
    edges = np.linspace(0, max_lag, n_lags + 1)
    which = np.digitize(d, edges) - 1
    keep = (which >= 0) & (which < n_lags)
    counts = np.bincount(which[keep], minlength=n_lags)
    sums = np.bincount(which[keep], weights=g[keep], minlength=n_lags)
    dsum = np.bincount(which[keep], weights=d[keep], minlength=n_lags)
    ok = counts > 0
    return dsum[ok] / counts[ok], sums[ok] / counts[ok], counts[ok]


def fit_exponential_variogram(xy: np.ndarray, z: np.ndarray, max_range: float) -> np.ndarray:
    """[psill, range, nugget] by least squares weighted by √(pair count), bounded to ≥ 0 and range ≤ max_range."""
    lags, gamma, counts = empirical_semivariogram(xy, z)
    if len(lags) == 0:  # compact layouts (a 2 x 2 cluster): no pair within half the largest distance
        d_max = float(np.max(np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))))
        lags, gamma, counts = empirical_semivariogram(xy, z, max_lag=d_max * (1 + 1e-9))
    var = float(z.var()) or 1e-6
    w = np.sqrt(counts / counts.sum())

    def resid(p):
        return w * (exponential_variogram(p, lags) - gamma)

    x0 = [var, min(max_range, lags.max()), 0.0]
    lo, hi = [1e-9, 1e-3 * max_range, 0.0], [10 * var + 1e-6, max_range, 10 * var + 1e-6]
    return least_squares(resid, np.clip(x0, lo, hi), bounds=(lo, hi)).x


def krige_slot(xy: np.ndarray, z: np.ndarray, xy_pred: np.ndarray, vparams, eps: float = 1e-10) -> np.ndarray:
    """Ordinary kriging of z [T, n] at xy [n, 2] onto xy_pred [P, 2] for all T frames at once. -> [T, P]"""
    n = len(xy)
    a = np.zeros((n + 1, n + 1))
    a[:n, :n] = -exponential_variogram(vparams, cdist(xy, xy))
    np.fill_diagonal(a, 0.0)
    a[n, :], a[:, n], a[n, n] = 1.0, 1.0, 0.0
    bd = cdist(xy, xy_pred)
    b = np.ones((n + 1, len(xy_pred)))
    b[:n] = -exponential_variogram(vparams, bd)
    b[:n][bd <= eps] = 0.0
    rhs = np.vstack([z.T, np.zeros((1, len(z)))])  # [n+1, T]: the data, 0 for the Lagrange row
    dual = scipy.linalg.solve(a, rhs, assume_a="sym")  # A is symmetric (indefinite)
    return dual.T @ b


class KrigingReconstructor(PerSlotReconstructor):
    """Batched ordinary kriging; the variogram is fitted per slot, pooled over its frames.

    max_range_m bounds the variogram range; None = twice the grid's side (512 m on our grid)."""

    name = "Kriging"

    def __init__(self, cell_m: float, max_range_m: float | None = None):
        super().__init__(cell_m)
        self.max_range_m = max_range_m

    def _max_range(self, grid: np.ndarray) -> float:
        if self.max_range_m is not None:
            return float(self.max_range_m)
        return 2.0 * float(np.ptp(grid[:, 0]) + self.cell_m)

    def _solve(self, xy, z, grid):
        if len(xy) < 3:  # too few sensors to fit a variogram: the mean of the readings
            return np.broadcast_to(z.mean(axis=1, keepdims=True), (len(z), len(grid)))
        vp = fit_exponential_variogram(xy, z, self._max_range(grid))
        return krige_slot(xy, z, grid, vp)


class PyKrigeReconstructor(KrigingReconstructor):
    """Reference: pykrige OrdinaryKriging per frame, with the same fitted variogram parameters."""

    name = "Kriging (pykrige)"
    SLUG = "pykrige"

    def _solve(self, xy, z, grid):
        from pykrige.ok import OrdinaryKriging

        if len(xy) < 3:
            return super()._solve(xy, z, grid)
        vp = fit_exponential_variogram(xy, z, self._max_range(grid))
        gx, gy = np.unique(grid[:, 0]), np.unique(grid[:, 1])
        out = np.empty((len(z), len(grid)))
        for t, zt in enumerate(z):
            ok = OrdinaryKriging(xy[:, 0], xy[:, 1], zt, variogram_model="exponential",
                                 variogram_parameters=[float(v) for v in vp], exact_values=True)
            zg, _ = ok.execute("grid", gx, gy, backend="vectorized")
            out[t] = np.asarray(zg).ravel()  # pykrige's grid is [y, x], row-major like ours
        return out


class GenieKriging(KrigingReconstructor):
    """Accuracy floor, not a competitor: knows the true UE positions of each slot and the path-loss
    model, so it computes the mean map exactly and kriges only the residual (the shadowing seen
    through the LOS/NLOS mixture). Bound to the slots whose UE positions it is given, in order."""

    name = "Genie (UE positions + model)"

    def __init__(self, channel, slot_ue_xy: np.ndarray, cell_m: float, max_range_m: float | None = None):
        super().__init__(cell_m, max_range_m)
        self.channel, self.slot_ue_xy = channel, np.asarray(slot_ue_xy)

    def _reconstruct(self, observed, mask):
        if len(observed) != len(self.slot_ue_xy):
            raise ValueError(f"GenieKriging is bound to {len(self.slot_ue_xy)} slots, got {len(observed)}")
        mean = self.channel.power_map_dbm(self.slot_ue_xy).astype(np.float64)  # [B, T, H, W]
        resid = super()._reconstruct(np.where(mask, observed - mean, 0.0), mask)
        return mean + resid
