"""Multi-UAV spectrum-cartography environment (Sections III-C, IV-B, V-B).

An episode is one scenario of n_T slots. `reset` senses slot 0 from the fixed initial positions;
each `step` moves every UAV by at most `max_move` cells per axis, senses the next slot (its T
frames at the UAVs' 3 × 3 footprints and the static sensors' cells), reconstructs it, and pays the
shared reward 30 − E_t, with E_t the MSE (dB²) between the reconstruction and the ground truth.
Cumulative MSE = Σ_t E_t over all n_T slots, slot 0 included (the same for every planner).

Observations are what the control centre can broadcast, never the ground truth: for each of the
last K slots (oldest first, zeros before the episode), 5 channels [K, 5, H, W]:
  0 the reconstruction, normalised as (dBm − mean) / std of the training maps
  1 the sensed cells of that slot
  2 this UAV's position (one-hot)
  3 the other UAVs' positions (the centre shares them)
  4 the slot clock: every cell = t / (n_T − 1), t the slot that entry was sensed in (0 before the episode),
    so the latest entry tells how many slots are left (the value of a position depends on it)
`state()` (for centralised critics) is [K, 4, H, W]: reconstruction, sensed cells, all UAV positions, clock.

The n_T-slot horizon is the end of the task: the last step is a *termination* (a critic must not
bootstrap past it), never a truncation.

`CartographyVecEnv` steps many episodes together with one batched reconstructor call per step;
`CartographyParallelEnv` wraps one episode in the PettingZoo ParallelEnv API.
"""
from __future__ import annotations

import functools

import numpy as np

from laeutils.core.io import plain
from laeutils.core.params import check_values
from laeutils.planning.sensors import apply_moves, footprint_mask, static_grid
from laeutils.reconstruction.api import Reconstructor


class CartographyVecEnv:
    """n_envs episodes of `maps` [E, n_T, T, H, W] dBm, stepped in lock-step."""

    def __init__(self, maps: np.ndarray, reconstructor: Reconstructor, *, n_uavs: int, static_spacing: int | None,
                 init_positions, max_move: int, uav_footprint: int, static_footprint: int, history: int,
                 reward_offset: float, norm: tuple[float, float]):
        """maps [E, n_T, T, H, W] dBm; norm = (mean dBm, std dB) for the observations' reconstruction channel.
        No defaults: `from_params` builds it from the `planning` section, so it never disagrees with the profile."""
        maps = np.asarray(maps)
        if maps.ndim != 5 or min(maps.shape) < 1:
            raise ValueError(f"maps must be [E, n_T, T, H, W] with every size >= 1, got shape {maps.shape}")
        if maps.shape[1] < 2:
            raise ValueError(f"maps has n_T = {maps.shape[1]} slots per episode: planning needs at least 2")
        bad = ~np.isfinite(maps)
        if bad.any():
            raise ValueError(f"maps hold {int(bad.sum())} non-finite cells (the first at [E, n_T, T, H, W] = "
                             f"{np.argwhere(bad)[0].tolist()}): the rewards and cumulative MSE would be NaN")
        self.maps, self.rec = maps, reconstructor
        self.n_slots, self.frames, h, w = maps.shape[1:]
        self.shape = (h, w)
        check_values("planning", plain({"n_uavs": n_uavs, "static_spacing": static_spacing, "max_move": max_move,
                                        "uav_footprint": uav_footprint, "static_footprint": static_footprint,
                                        "history": history, "reward_offset": reward_offset}))  # the files' rules
        if len(norm) != 2 or not np.isfinite(norm).all() or norm[1] <= 0:
            raise ValueError(f"norm={norm!r} must be (mean dBm, std dB > 0)")
        if init_positions is None:
            raise ValueError(f"init_positions=None: give a formation name {list(FORMATIONS)} or n_uavs (row, col) cells")
        init = init_positions_from(init_positions, n_uavs, self.shape)
        if not np.issubdtype(init.dtype, np.integer):
            raise ValueError(f"init_positions must be integer (row, col) cells, got {init.tolist()}")
        if init.shape != (n_uavs, 2) or (init < 0).any() or (init >= np.array(self.shape)).any():
            raise ValueError(f"init_positions must be {n_uavs} (row, col) cells inside {self.shape}, got {init.tolist()}")
        self.n_uavs, self.init, self.max_move, self.uav_fp = n_uavs, init.astype(np.int64), max_move, uav_footprint
        self.history, self.reward_offset, self.norm = history, float(reward_offset), (float(norm[0]), float(norm[1]))
        self.static_cells = static_grid(self.shape, static_spacing)
        self.static_mask = footprint_mask(self.static_cells[None], self.shape, static_footprint)[0] \
            if len(self.static_cells) else np.zeros(self.shape, bool)
        self.agents = [f"uav_{i}" for i in range(n_uavs)]

    @classmethod
    def from_params(cls, params: dict, maps: np.ndarray, reconstructor: Reconstructor,
                    norm: tuple[float, float]) -> "CartographyVecEnv":
        """The environment of the `planning` section on `maps` [E, n_T, T, H, W] dBm."""
        pl = params["planning"]
        return cls(maps, reconstructor, n_uavs=pl["n_uavs"], static_spacing=pl["static_spacing"],
                   init_positions=pl["init_positions"], max_move=pl["max_move"], uav_footprint=pl["uav_footprint"],
                   static_footprint=pl["static_footprint"], history=pl["history"], reward_offset=pl["reward_offset"],
                   norm=norm)

    # --- episode control -------------------------------------------------------------------------
    def reset(self, episodes) -> np.ndarray:
        """Start the given episode indices [n_envs]; sense slot 0 at the initial positions. -> obs."""
        raw = np.asarray(episodes)
        if raw.ndim != 1 or len(raw) == 0:
            raise ValueError(f"episodes must be a non-empty 1-D list of episode indices, got {raw.tolist()}")
        if not np.issubdtype(raw.dtype, np.integer) or (raw < 0).any() or (raw >= len(self.maps)).any():
            raise ValueError(f"episodes must be integers in [0, {len(self.maps) - 1}], got {raw.tolist()}")
        self.episodes = raw.astype(np.int64)
        n = len(self.episodes)
        self.t = 0
        self.positions = np.repeat(self.init[None], n, axis=0)
        self.recon_hist = np.zeros((n, self.history, *self.shape), np.float32)
        self.sensed_hist = np.zeros((n, self.history, *self.shape), bool)
        self.pos_hist = np.zeros((n, self.history, self.n_uavs, 2), np.int64)
        self.pos_valid = np.zeros((n, self.history), bool)
        self.clock_hist = np.zeros((n, self.history), np.float32)
        self.errors = np.zeros((n, self.n_slots))
        self.trajectory = np.zeros((n, self.n_slots, self.n_uavs, 2), np.int64)
        self._sense()
        return self.observations()

    @property
    def done(self) -> bool:
        """True after the n_T-th slot: the episode has terminated (not truncated)."""
        return self.t >= self.n_slots - 1

    def step(self, actions: np.ndarray):
        """actions [n_envs, M, 2] in [−1, 1] (d_row, d_col). -> (obs, rewards [n_envs], done = terminated)."""
        if not hasattr(self, "episodes"):
            raise RuntimeError("step() before reset(): call reset(episodes) first")
        if self.done:
            raise RuntimeError("episode is over: call reset")
        actions = np.asarray(actions, np.float64)
        if actions.shape != self.positions.shape:
            raise ValueError(f"actions must be [n_envs, M, 2] = {self.positions.shape}, got {actions.shape}")
        if not np.isfinite(actions).all():
            bad = np.argwhere(~np.isfinite(actions))[0].tolist()
            raise ValueError(f"actions must be finite (a diverging planner?): non-finite value at [env, uav, axis] = {bad}")
        self.positions = apply_moves(self.positions, actions, self.max_move, self.shape)
        self.t += 1
        err = self._sense()
        return self.observations(), self.reward_offset - err, self.done

    def reconstruction_error(self, positions: np.ndarray, truth: np.ndarray):
        """Sense `truth` [n, T, H, W] dBm at UAV cells [n, M, 2] (and the static sensors) and reconstruct it.
        -> (E_t [n] dB², reconstruction [n, T, H, W] dBm, mask [n, H, W])."""
        mask = self.sensing_mask(positions)
        recon = self.rec.reconstruct(np.where(mask[:, None], truth, np.nan).astype(np.float32), mask)
        return ((recon.astype(np.float64) - truth) ** 2).mean(axis=(1, 2, 3)), recon, mask

    def static_errors(self, episodes) -> np.ndarray:
        """E_t [n, n_T] (dB²) of the given episodes with every UAV at its start cell in every slot (Static UAVs),
        in one batched reconstruction; does not touch the running episodes."""
        episodes = np.asarray(episodes)
        n = len(episodes)
        truth = np.asarray(self.maps[episodes], np.float64).reshape(n * self.n_slots, *self.maps.shape[2:])
        start = np.repeat(self.init[None], n * self.n_slots, axis=0)
        return self.reconstruction_error(start, truth)[0].reshape(n, self.n_slots)

    def _sense(self) -> np.ndarray:
        err, recon, mask = self.reconstruction_error(self.positions, self.maps[self.episodes, self.t])
        self.errors[:, self.t] = err
        self.trajectory[:, self.t] = self.positions
        self.last_recon, self.last_mask = recon, mask
        roll = lambda a, new: np.concatenate([a[:, 1:], new[:, None]], axis=1)  # noqa: E731
        self.recon_hist = roll(self.recon_hist, ((recon.mean(axis=1) - self.norm[0]) / self.norm[1]).astype(np.float32))
        self.sensed_hist = roll(self.sensed_hist, mask)
        self.pos_hist = roll(self.pos_hist, self.positions)
        self.pos_valid = roll(self.pos_valid, np.ones(len(mask), bool))
        self.clock_hist = roll(self.clock_hist, np.full(len(mask), self.t / (self.n_slots - 1), np.float32))
        return err

    def sensing_mask(self, positions: np.ndarray) -> np.ndarray:
        """[n, M, 2] UAV cells -> [n, H, W] bool: UAV footprints ∪ static sensors."""
        return footprint_mask(positions, self.shape, self.uav_fp) | self.static_mask

    # --- what the control centre broadcasts ------------------------------------------------------
    def _position_maps(self) -> np.ndarray:
        """[n, K, M, H, W] one-hot UAV positions per kept slot (zeros for slots before the episode)."""
        n = len(self.episodes)
        out = np.zeros((n, self.history, self.n_uavs, *self.shape), np.float32)
        e, k, m = np.nonzero(np.broadcast_to(self.pos_valid[:, :, None], (n, self.history, self.n_uavs)))
        out[e, k, m, self.pos_hist[e, k, m, 0], self.pos_hist[e, k, m, 1]] = 1.0
        return out

    def _clock_maps(self) -> np.ndarray:
        """[n, K, H, W]: each kept slot's t / (n_T − 1) in every cell."""
        return np.broadcast_to(self.clock_hist[:, :, None, None], (*self.clock_hist.shape, *self.shape))

    def observations(self) -> np.ndarray:
        """[n_envs, M, K, 5, H, W] float32 (see the module docstring)."""
        pos = self._position_maps()
        others = pos.sum(axis=2, keepdims=True) - pos
        n, k, m = pos.shape[:3]
        common = np.stack([self.recon_hist, self.sensed_hist.astype(np.float32)], axis=2)  # [n, K, 2, H, W]
        common = np.broadcast_to(common[:, None], (n, m, k, 2, *self.shape))
        clock = np.broadcast_to(self._clock_maps()[:, None, :, None], (n, m, k, 1, *self.shape))
        return np.concatenate([common, pos.transpose(0, 2, 1, 3, 4)[:, :, :, None],
                               others.transpose(0, 2, 1, 3, 4)[:, :, :, None], clock], axis=3)

    def state(self) -> np.ndarray:
        """[n_envs, K, 4, H, W] float32 global state: reconstruction, sensed cells, all UAV positions, clock."""
        return np.stack([self.recon_hist, self.sensed_hist.astype(np.float32), self._position_maps().sum(axis=2),
                         self._clock_maps()], axis=2)

    def cumulative_mse(self) -> np.ndarray:
        """Σ_t E_t over the slots sensed so far, [n_envs] dB²."""
        return self.errors[:, : self.t + 1].sum(axis=1)


def default_init_positions(n_uavs: int, shape: tuple[int, int]) -> np.ndarray:
    """UAVs start together near the centre: a 2-wide formation 4 cells apart ((30, 30), (30, 34), ... on 64 × 64)."""
    c = np.array(shape) // 2
    offsets = np.array([[-2, -2], [-2, 2], [2, -2], [2, 2]] + [[-2 + 4 * (i // 2), -2 + 4 * (i % 2)] for i in range(4, 16)])
    if n_uavs > len(offsets):
        raise ValueError(f"default_init_positions supports up to {len(offsets)} UAVs, got {n_uavs}")
    return c + offsets[:n_uavs]


FORMATIONS = {
    "centre": "a 2-wide cluster 4 cells apart around the centre ((30, 30), (30, 34), (34, 30), (34, 34) on 64 × 64)",
    "quadrants": "the centres of the four quadrants, (H/4, W/4), (3H/4, 3W/4), (H/4, 3W/4), (3H/4, W/4) in that order "
                 "(the first M of them; on 64 × 64: (16, 16), (48, 48), (16, 48), (48, 16))",
    "corners": "one cell in from the four corners, in the order of `quadrants` ((1, 1), (62, 62), (1, 62), (62, 1))",
}


def formation(name: str, n_uavs: int, shape: tuple[int, int]) -> np.ndarray:
    """Initial UAV cells [M, 2] (row, col) of a named formation (see FORMATIONS)."""
    h, w = shape
    if name == "centre":
        return default_init_positions(n_uavs, shape)
    if name not in FORMATIONS:
        raise ValueError(f"formation {name!r} is not one of {list(FORMATIONS)}")
    lo_r, hi_r, lo_c, hi_c = ((h // 4, 3 * h // 4, w // 4, 3 * w // 4) if name == "quadrants" else (1, h - 2, 1, w - 2))
    cells = np.array([[lo_r, lo_c], [hi_r, hi_c], [lo_r, hi_c], [hi_r, lo_c]])
    if n_uavs > len(cells):
        raise ValueError(f"formation {name!r} has {len(cells)} places, got n_uavs={n_uavs}: give the cells as a list")
    return cells[:n_uavs]


def init_positions_from(spec, n_uavs: int, shape: tuple[int, int]) -> np.ndarray:
    """`planning.init_positions`: a formation name (FORMATIONS) or a list of n_uavs [row, col] cells -> [M, 2]."""
    if isinstance(spec, str):
        return formation(spec, n_uavs, shape)
    return np.asarray(spec)


try:
    from pettingzoo import ParallelEnv as _ParallelBase
except ImportError:  # pettingzoo is a dependency; keep the core usable without it
    _ParallelBase = object


class CartographyParallelEnv(_ParallelBase):
    """One episode at a time behind the PettingZoo ParallelEnv API (reset(seed, options), step(actions), state())."""

    metadata = {"name": "lae_cartography_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, vec: CartographyVecEnv):
        from gymnasium import spaces

        self.vec, self.render_mode = vec, None
        self.possible_agents = list(vec.agents)
        h, w = vec.shape
        self._obs_space = spaces.Box(-np.inf, np.inf, (vec.history, 5, h, w), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.state_space = spaces.Box(-np.inf, np.inf, (vec.history, 4, h, w), np.float32)
        self.agents: list[str] = []
        self._rng = np.random.default_rng()

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return self._obs_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return self._act_space

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            for i, a in enumerate(self.possible_agents):
                self._act_space.seed(seed + i)
        episode = (options or {}).get("episode")
        if episode is None:
            episode = int(self._rng.integers(len(self.vec.maps)))
        elif not isinstance(episode, (int, np.integer)) or isinstance(episode, bool):
            raise ValueError(f"options['episode']={episode!r} must be an integer episode index")
        obs = self.vec.reset([episode])[0]
        self.agents = list(self.possible_agents)
        infos = {a: {"error_db2": float(self.vec.errors[0, 0]), "slot": 0} for a in self.agents}
        return {a: obs[i] for i, a in enumerate(self.agents)}, infos

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("no live agents: call reset() first (the episode has terminated or never started)")
        missing, extra = set(self.agents) - set(actions), set(actions) - set(self.agents)
        if missing or extra:
            raise ValueError(f"actions must have one entry per live agent {self.agents}: "
                             f"missing {sorted(missing)}, unknown {sorted(extra)}")
        act = np.stack([np.asarray(actions[a], np.float64) for a in self.agents])[None]
        obs, reward, done = self.vec.step(act)
        t = self.vec.t
        observations = {a: obs[0, i] for i, a in enumerate(self.agents)}
        rewards = {a: float(reward[0]) for a in self.agents}
        terminations = {a: bool(done) for a in self.agents}  # the n_T-slot horizon ends the task
        truncations = {a: False for a in self.agents}
        infos = {a: {"error_db2": float(self.vec.errors[0, t]), "slot": t} for a in self.agents}
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self):
        return self.vec.state()[0]

    def render(self):
        return None

    def close(self):
        pass
