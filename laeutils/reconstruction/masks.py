"""Sensor masks: which cells of the H×W grid are observed in a slot (True = sensed).

A pixel mask is constant over the T frames of a slot (the sensors do not move within a slot,
Eq. pixel-mask constancy), so masks are [B, H, W]; `expand_time` broadcasts them to [B, T, H, W].
"""
from __future__ import annotations

import numpy as np


def n_sensed(ratio: float, shape: tuple[int, int]) -> int:
    """Number of sensed cells for a sensing ratio ρ: round(ρ·H·W), at least 1."""
    if not 0 < ratio <= 1:
        raise ValueError(f"sensing ratio {ratio!r} must lie in (0, 1]")
    return max(1, int(round(ratio * shape[0] * shape[1])))


def random_sensor_masks(rng: np.random.Generator, n: int, shape: tuple[int, int], ratio: float) -> np.ndarray:
    """n masks [n, H, W] bool, each with exactly n_sensed(ratio) cells drawn uniformly without replacement."""
    k, cells = n_sensed(ratio, shape), shape[0] * shape[1]
    idx = np.argsort(rng.random((n, cells)), axis=1)[:, :k]
    out = np.zeros((n, cells), bool)
    np.put_along_axis(out, idx, True, axis=1)
    return out.reshape(n, *shape)


def evaluation_masks(n: int, shape: tuple[int, int], ratio: float, seed: int) -> np.ndarray:
    """The shared test masks [n, H, W]: mask i of (ratio, seed) is the same for every method and run."""
    ss = np.random.SeedSequence(entropy=seed, spawn_key=(int(round(ratio * 1e6)),))
    return random_sensor_masks(np.random.default_rng(ss), n, shape, ratio)


def expand_time(mask: np.ndarray, frames: int) -> np.ndarray:
    """[B, H, W] -> [B, T, H, W] (a view)."""
    return np.broadcast_to(mask[:, None], (mask.shape[0], frames, *mask.shape[1:]))
