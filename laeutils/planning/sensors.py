"""Sensor footprints for the planning stage (Section V-B): UAVs sense the 3 × 3 cells around them,
static sensors their own cell on a regular grid. Positions are (row, col) cells; masks [H, W] bool."""
from __future__ import annotations

import numpy as np


def static_grid(shape: tuple[int, int], spacing: int | None) -> np.ndarray:
    """Static sensor cells [M_s, 2] (row, col) every `spacing` cells, centred (offset spacing // 2); none if None."""
    if spacing is None:
        return np.zeros((0, 2), np.int64)
    if not isinstance(spacing, (int, np.integer)) or spacing < 1:
        raise ValueError(f"static spacing {spacing!r} must be a positive integer number of cells, or None")
    rows = np.arange(spacing // 2, shape[0], spacing)
    cols = np.arange(spacing // 2, shape[1], spacing)
    return np.stack(np.meshgrid(rows, cols, indexing="ij"), -1).reshape(-1, 2)


def footprint_mask(positions: np.ndarray, shape: tuple[int, int], footprint: int) -> np.ndarray:
    """[..., M, 2] cell positions -> [..., H, W] bool: the footprint × footprint cells around each
    position (clipped at the grid's edges). footprint must be odd (1 = the cell itself); every position
    must be an integer cell of the grid (0 <= row < H, 0 <= col < W)."""
    if footprint < 1 or footprint % 2 == 0:
        raise ValueError(f"footprint {footprint!r} must be an odd number of cells >= 1")
    positions = np.asarray(positions)
    if positions.ndim < 2 or positions.shape[-1] != 2 or not np.issubdtype(positions.dtype, np.integer):
        raise ValueError(f"positions must be integer (row, col) cells of shape [..., M, 2], "
                         f"got {positions.dtype} {list(positions.shape)}")
    off = (positions < 0).any(-1) | (positions[..., 0] >= shape[0]) | (positions[..., 1] >= shape[1])
    if off.any():
        raise ValueError(f"positions {positions[off][:4].tolist()} lie outside the {shape[0]} × {shape[1]} grid "
                         f"(rows 0..{shape[0] - 1}, cols 0..{shape[1] - 1}): clip them first (apply_moves does)")
    r = footprint // 2
    # rows within r of each position [..., M, H], cols [..., M, W]; a cell is sensed if some position covers both
    near_row = np.abs(np.arange(shape[0]) - positions[..., 0:1]) <= r
    near_col = np.abs(np.arange(shape[1]) - positions[..., 1:2]) <= r
    covered = np.swapaxes(near_row, -1, -2).astype(np.float32) @ near_col.astype(np.float32)
    return covered > 0


def apply_moves(positions: np.ndarray, actions: np.ndarray, max_move: int, shape: tuple[int, int]) -> np.ndarray:
    """Continuous actions in [−1, 1]² -> integer moves of at most max_move cells per axis, clipped to the grid.

    positions [..., M, 2] (row, col); actions [..., M, 2] (d_row, d_col), clipped to [−1, 1] first.
    Two UAVs may share a cell: their footprints then overlap (no collision avoidance is enforced;
    the planner pays for it through a smaller sensed area).
    """
    moves = np.rint(np.clip(actions, -1.0, 1.0) * max_move).astype(np.int64)
    new = positions + moves
    new[..., 0] = np.clip(new[..., 0], 0, shape[0] - 1)
    new[..., 1] = np.clip(new[..., 1], 0, shape[1] - 1)
    return new


def random_planning_masks(rng: np.random.Generator, n: int, shape: tuple[int, int], n_uavs=(1, 4),
                          spacings=(4, 8, 16, None), uav_footprint: int = 3, static_footprint: int = 1) -> np.ndarray:
    """Masks drawn like the planning environment's: [n, H, W] bool, each the union of a static grid of a
    random spacing from `spacings` (None = no static sensors) and 3 × 3 footprints of a random number
    (in [n_uavs[0], n_uavs[1]]) of UAVs at uniformly random cells."""
    out = np.zeros((n, *shape), bool)
    for b in range(n):
        s = spacings[int(rng.integers(len(spacings)))]
        cells = static_grid(shape, s)
        if len(cells):
            out[b] |= footprint_mask(cells[None], shape, static_footprint)[0]
        m = int(rng.integers(n_uavs[0], n_uavs[1] + 1))
        pos = np.column_stack([rng.integers(0, shape[0], m), rng.integers(0, shape[1], m)])
        out[b] |= footprint_mask(pos[None], shape, uav_footprint)[0]
    return out


def local_moves(radius: int) -> np.ndarray:
    """[C, 2] moves within ±radius cells per axis, staying first, then by |d_row| + |d_col|."""
    axis = np.arange(-radius, radius + 1)
    moves = np.array([(dr, dc) for dr in axis for dc in axis])
    return moves[np.argsort(np.abs(moves).sum(axis=1), kind="stable")]
