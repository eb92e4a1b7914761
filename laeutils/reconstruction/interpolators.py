"""Classical interpolators behind the shared API: nearest neighbour, inverse-distance weighting and
thin-plate splines (scipy's RBFInterpolator). Sensors are fixed within a slot, so each is built
once per slot and evaluated for all frames at once."""
from __future__ import annotations

import warnings

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from laeutils.reconstruction.api import PerSlotReconstructor


class NearestReconstructor(PerSlotReconstructor):
    """Each cell takes the reading of its nearest sensor."""

    name = "Nearest"

    def _solve(self, xy, z, grid):
        _, nearest = cKDTree(xy).query(grid)
        return z[:, nearest]


class IDWReconstructor(PerSlotReconstructor):
    """Inverse-distance weighting with weights d^−power over all sensors; exact at sensed cells."""

    name = "IDW"

    def __init__(self, cell_m: float, power: float = 2.0):
        super().__init__(cell_m)
        self.power = power

    def _solve(self, xy, z, grid):
        d = cdist(grid, xy)
        hit = d < 1e-9
        w = np.where(hit, 0.0, 1.0 / np.maximum(d, 1e-9) ** self.power)
        w[hit.any(1)] = hit[hit.any(1)]  # a sensed cell keeps its own reading
        w /= w.sum(1, keepdims=True)
        return z @ w.T


class TPSReconstructor(PerSlotReconstructor):
    """Thin-plate spline (degree-1 polynomial, no smoothing): interpolates the readings exactly.

    Fallbacks: fewer than 4 sensors -> the mean of the readings; collinear sensors (no plane fits) ->
    a constant instead of the plane as the polynomial part."""

    name = "TPS"

    def __init__(self, cell_m: float, smoothing: float = 0.0):
        super().__init__(cell_m)
        self.smoothing = smoothing

    def _solve(self, xy, z, grid):
        if len(xy) < 4:
            return np.broadcast_to(z.mean(axis=1, keepdims=True), (len(z), len(grid)))
        try:
            f = RBFInterpolator(xy, z.T, kernel="thin_plate_spline", smoothing=self.smoothing)
        except np.linalg.LinAlgError:  # collinear sensors: the degree-1 polynomial is not identifiable
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                f = RBFInterpolator(xy, z.T, kernel="thin_plate_spline", smoothing=self.smoothing, degree=0)
        return f(grid).T
