"""Pedestrian mobility on a crossroad at the centre of the area.

Two perpendicular roads of width w cross at the centre c = area/2: road 0 runs along x
(|y − c| ≤ w/2), road 1 along y (|x − c| ≤ w/2). A pedestrian keeps a lateral offset o from its
road's centre line and walks at a constant speed v ~ U[v_min, v_max] m/s. When it heads
towards the intersection it decides once to turn (probability turn_prob) onto the other road,
at a uniformly drawn lateral offset of that road and in a random direction; the turn happens
inside the intersection square, so the path stays on the roads and its length per frame is
exactly v·Δt. At the edge of the area it turns back (walks the road in the other direction).

Modelling choices the paper leaves open: road width, turn probability, reflection at the
boundary, constant speed per pedestrian, start uniform on the roads.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class _Walker:
    road: int
    s: float  # along-road coordinate, m
    o: float  # lateral offset from the road's centre line, m
    direction: int  # +1 or -1 along the road
    speed: float  # m/s
    decided: bool = False
    turn_at: float | None = None
    turn_offset: float = 0.0
    turn_direction: int = 1

    def xy(self, c: float) -> tuple[float, float]:
        return (self.s, c + self.o) if self.road == 0 else (c + self.o, self.s)


class Crossroad:
    """Crossroad of two roads of width `road_width_m` through the centre of an `area_m` square."""

    def __init__(self, area_m: float, road_width_m: float, speed_mps: tuple[float, float], turn_prob: float):
        if not 0 < road_width_m < area_m:
            raise ValueError(f"road_width_m={road_width_m} must lie in (0, area_m={area_m})")
        if not 0 <= turn_prob <= 1:
            raise ValueError(f"turn_prob={turn_prob} must be a probability in [0, 1]")
        if not 0 < speed_mps[0] <= speed_mps[1]:
            raise ValueError(f"speed_mps={tuple(speed_mps)} must be [v_min, v_max] m/s with 0 < v_min <= v_max")
        self.area_m, self.width_m = float(area_m), float(road_width_m)
        self.speed_mps, self.turn_prob = (float(speed_mps[0]), float(speed_mps[1])), float(turn_prob)
        self.c = self.area_m / 2

    @classmethod
    def from_params(cls, params: dict) -> "Crossroad":
        m = params["mobility"]
        return cls(params["grid"]["area_m"], m["road_width_m"], tuple(m["speed_mps"]), m["turn_prob"])

    def on_road(self, xy: np.ndarray, tol: float = 1e-6) -> np.ndarray:
        """True where a position [..., 2] in m lies on one of the two roads and inside the area."""
        x, y = xy[..., 0], xy[..., 1]
        inside = (x >= -tol) & (x <= self.area_m + tol) & (y >= -tol) & (y <= self.area_m + tol)
        half = self.width_m / 2 + tol
        return inside & ((np.abs(y - self.c) <= half) | (np.abs(x - self.c) <= half))

    def _spawn(self, rng: np.random.Generator) -> _Walker:
        half = self.width_m / 2
        return _Walker(road=int(rng.integers(2)), s=float(rng.uniform(0, self.area_m)),
                       o=float(rng.uniform(-half, half)), direction=int(rng.choice((-1, 1))),
                       speed=float(rng.uniform(*self.speed_mps)))

    def _decide(self, w: _Walker, rng: np.random.Generator) -> None:
        half = self.width_m / 2
        w.decided, w.turn_at = True, None
        if rng.random() < self.turn_prob:
            offset = float(rng.uniform(-half, half))
            turn_at = self.c + offset
            if w.direction * (turn_at - w.s) >= 0:  # the turning point is still ahead
                w.turn_at, w.turn_offset, w.turn_direction = turn_at, offset, int(rng.choice((-1, 1)))

    def _advance(self, w: _Walker, dist: float, rng: np.random.Generator) -> None:
        while dist > 1e-12:
            if not w.decided and w.direction * (self.c - w.s) > 0:
                self._decide(w, rng)
            edge = self.area_m if w.direction > 0 else 0.0
            to_edge = abs(edge - w.s)
            to_turn = w.direction * (w.turn_at - w.s) if w.turn_at is not None else np.inf
            step = min(dist, to_edge, to_turn)
            w.s += w.direction * step
            dist -= step
            if w.turn_at is not None and step == to_turn:
                # on road r at (s = c + o', lateral o) -> on the other road at (s = c + o, lateral o')
                w.road, w.s, w.o = 1 - w.road, self.c + w.o, w.turn_offset
                w.direction, w.turn_at, w.decided = w.turn_direction, None, True
            elif step == to_edge:  # reached the edge of the area: turn back
                w.s, w.direction, w.decided, w.turn_at = edge, -w.direction, False, None

    def simulate(self, rng: np.random.Generator, n_ues: int, n_frames: int, frame_interval_s: float):
        """Positions [n_frames, n_ues, 2] in m (x, y) and speeds [n_ues] in m/s."""
        walkers = [self._spawn(rng) for _ in range(n_ues)]
        xy = np.empty((n_frames, n_ues, 2))
        for t in range(n_frames):
            for i, w in enumerate(walkers):
                if t:
                    self._advance(w, w.speed * frame_interval_s, rng)
                xy[t, i] = w.xy(self.c)
        return xy, np.array([w.speed for w in walkers])
