"""Heuristic planners (the bars the learned planners must clear) and the evaluation protocol.

A planner sees what the control centre knows (positions, sensed cells, reconstructions: the
environment's public state and observations, never the ground truth) and returns actions
[n_envs, M, 2] in [−1, 1] (d_row, d_col), scaled by the environment to ±max_move cells.
"""
from __future__ import annotations

import numpy as np
from scipy.ndimage import distance_transform_edt

from laeutils.core.progress import bar
from laeutils.planning.env import CartographyVecEnv
from laeutils.planning.sensors import footprint_mask


class Planner:
    name = "planner"
    slug = "planner"  # short key for metrics files
    uses_rng = False  # True where act or reset draws from rng; else every repeat flies the same slots

    def reset(self, env: CartographyVecEnv, rng: np.random.Generator) -> None:
        pass

    def act(self, env: CartographyVecEnv, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        raise NotImplementedError


class StaticOnly(Planner):
    """UAVs never move: a floor."""

    name = "Static UAVs"
    slug = "static"

    def act(self, env, obs, rng):
        return np.zeros(env.positions.shape)


class RandomMoves(Planner):
    """Uniform random actions in [−1, 1]² (the paper's Random baseline)."""

    name = "Random"
    slug = "random"
    uses_rng = True

    def act(self, env, obs, rng):
        return rng.uniform(-1.0, 1.0, env.positions.shape)


def _towards(pos: np.ndarray, target: np.ndarray, max_move: int) -> np.ndarray:
    """Action that moves pos towards target by at most max_move cells per axis (exact after rounding)."""
    return np.clip(target - pos, -max_move, max_move) / max_move


class Lawnmower(Planner):
    """The UAVs split the area into vertical strips and sweep theirs boustrophedon-style:
    lanes `lane` cells apart (the footprint's width), at most max_move cells per axis per slot."""

    name = "Lawnmower"
    slug = "lawnmower"

    def __init__(self, lane: int = 3):
        self.lane = lane

    def reset(self, env, rng):
        h, w = env.shape
        edges = np.linspace(0, w, env.n_uavs + 1).astype(int)
        r = env.uav_fp // 2
        self.paths = []
        for i in range(env.n_uavs):
            c0, c1 = edges[i] + r, max(edges[i] + r, edges[i + 1] - 1 - r)
            lanes = np.arange(r, h - r, self.lane)
            start = int(np.argmin(np.abs(lanes - env.init[i, 0])))  # the lane nearest the start
            order = np.concatenate([lanes[start:], lanes[:start][::-1]])
            path = []
            for k, row in enumerate(order):
                ends = (c0, c1) if k % 2 == 0 else (c1, c0)
                path += [(row, ends[0]), (row, ends[1])]
            self.paths.append(np.array(path))
        self.next = np.zeros((len(env.episodes), env.n_uavs), np.int64)

    def act(self, env, obs, rng):
        act = np.zeros(env.positions.shape)
        for e in range(len(env.episodes)):
            for i in range(env.n_uavs):
                path = self.paths[i]
                while self.next[e, i] < len(path) - 1 and (env.positions[e, i] == path[self.next[e, i]]).all():
                    self.next[e, i] += 1
                act[e, i] = _towards(env.positions[e, i], path[self.next[e, i]], env.max_move)
        return act


class GreedyInformative(Planner):
    """Each UAV in turn moves to the reachable cell farthest from every sensed cell (static sensors,
    the footprints of the last K slots, and the footprints the UAVs before it just chose), so UAVs
    spread out and do not pick the same cell. Ties go to the smallest move."""

    name = "Greedy"  # farthest from sensed (laeutils.core.names)
    slug = "greedy"

    def act(self, env, obs, rng):
        h, w = env.shape
        m = env.max_move
        moves = np.array([(dr, dc) for dr in range(-m, m + 1) for dc in range(-m, m + 1)])
        moves = moves[np.argsort(np.abs(moves).sum(1), kind="stable")]
        act = np.zeros(env.positions.shape)
        for e in range(len(env.episodes)):
            sensed = env.static_mask | env.sensed_hist[e].any(axis=0)
            for i in range(env.n_uavs):
                dist = distance_transform_edt(~sensed) if not sensed.all() else np.zeros((h, w))
                cand = np.clip(env.positions[e, i] + moves, 0, [h - 1, w - 1])
                best = cand[np.argmax(dist[cand[:, 0], cand[:, 1]])]
                act[e, i] = (best - env.positions[e, i]) / m
                sensed = sensed | footprint_mask(best[None], (h, w), env.uav_fp)
        return act


def evaluate_planner(planner: Planner, env: CartographyVecEnv, episodes, repeats: int, seed: int = 0,
                     progress: bool = True) -> dict:
    """Run `planner` on `episodes` (all stepped together), `repeats` times with seeds (seed, repeat).

    A planner that draws nothing from rng (uses_rng False) flies the same moves in every repeat, and the
    environment (reset, footprints, the reward reconstructor with its per-call seeded patch draws) is a
    deterministic function of the moves: it is flown once and its result repeated (bit-identical to flying it
    `repeats` times: tests/test_env.py).
    Returns per-slot errors [R, E, n_T] (dB²), cumulative MSE per episode [R, E], its mean over
    episodes and repeats, the std over repeats of the per-repeat mean, and trajectories [R, E, n_T, M, 2].
    """
    if not isinstance(repeats, (int, np.integer)) or isinstance(repeats, bool) or repeats < 1:
        raise ValueError(f"repeats={repeats!r} must be an integer >= 1")
    episodes = np.asarray(episodes)
    errors = np.zeros((repeats, len(episodes), env.n_slots))
    traj = np.zeros((repeats, len(episodes), env.n_slots, env.n_uavs, 2), np.int64)
    steps = bar(desc=f"{planner.name}: slots ({env.rec.name} reward)", total=repeats * (env.n_slots - 1),
                disable=not progress, leave=False)
    flown = repeats if planner.uses_rng else 1  # the environment is a deterministic function of the moves
    for r in range(flown):
        rng = np.random.default_rng([seed, r])
        obs = env.reset(episodes)
        planner.reset(env, rng)
        while not env.done:
            obs, _, _ = env.step(planner.act(env, obs, rng))
            steps.update(repeats // flown)
        errors[r], traj[r] = env.errors, env.trajectory
    errors[flown:], traj[flown:] = errors[0], traj[0]  # a planner that draws nothing repeats itself exactly
    steps.close()
    cum = errors.sum(axis=-1)
    per_repeat = cum.mean(axis=1)
    return {"planner": planner.name, "per_slot_mse": errors, "cumulative_mse": cum,
            "cumulative_mse_mean": float(per_repeat.mean()),
            "cumulative_mse_std": float(per_repeat.std(ddof=1)) if repeats > 1 else 0.0, "trajectories": traj}


def replay(env: CartographyVecEnv, episode: int, trajectory: np.ndarray) -> np.ndarray:
    """Re-run one episode along a recorded trajectory [n_T, M, 2] (cells) -> its reconstructions [n_T, H, W] dBm
    (first frame of each slot), for figures."""
    env.reset([episode])
    if not (env.positions[0] == trajectory[0]).all():
        raise ValueError(f"the trajectory starts at {trajectory[0].tolist()}, the environment at {env.positions[0].tolist()}")
    out = [env.last_recon[0, 0]]
    for t in range(1, env.n_slots):
        env.step(((trajectory[t] - env.positions[0]) / env.max_move)[None])
        out.append(env.last_recon[0, 0])
    return np.stack(out)
