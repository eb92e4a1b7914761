"""What the learned reconstructors (RecMAE, AE) share: dBm normalisation and random pixel masks in torch."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch


@dataclass(frozen=True)
class Normaliser:
    """x_norm = (x_dBm − mean_dbm) / std_db, constants from the training set, stored with the checkpoint."""

    mean_dbm: float
    std_db: float

    @classmethod
    def fit(cls, maps_dbm: np.ndarray) -> "Normaliser":
        m = np.asarray(maps_dbm, np.float64)
        return cls(float(m.mean()), float(m.std()))


def random_pixel_masks(batch: int, shape: tuple[int, int], ratio: float, generator: torch.Generator) -> torch.Tensor:
    """[B, H, W] bool, exactly round(ratio·H·W) sensed cells per sample (at least 1)."""
    cells = shape[0] * shape[1]
    k = max(1, int(round(ratio * cells)))
    idx = torch.rand(batch, cells, generator=generator).argsort(dim=1)[:, :k]
    out = torch.zeros(batch, cells, dtype=torch.bool)
    out.scatter_(1, idx, True)
    return out.reshape(batch, *shape)
