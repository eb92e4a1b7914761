"""Yardsticks that use the ground truth (issue 10): not planners a UAV could run, but references that
tell how much room the move limit leaves.

    OneStepOracle      each UAV in turn takes, among its (2·max_move + 1)² moves (or a k × k lattice of them),
                       the one whose sensed map
                       gives the lowest error against the truth of the next slot, given the choices of the
                       UAVs before it (the later ones stay put while it chooses). Myopic: a far-sighted
                       planner can beat it.
    PresentFieldOracle the same search scored on the truth of the *present* slot (the one just sensed), not the
                       next one's: what knowing the present field alone is worth. The gap to OneStepOracle is
                       what knowing the future adds (issue 44).
    placement_floor    each slot, the footprints placed anywhere (no move limit): greedily on a candidate grid
                       that includes the start cells (UAV 1 at its best cell, then UAV 2 given UAV 1, ...),
                       kept only where it beats the start placement, then refined by coordinate descent
                       (each UAV in turn moves within ±refine_radius cells while that lowers the error).
                       Every trajectory the environment allows is one of these placements, so up to the
                       search it bounds every planner from below; with a deterministic reward it is at most
                       Static UAVs' error in every slot (the start placement is its first candidate).

    OpenLoop           the best fixed move sequence per UAV (the same in every episode), searched on the
                       training episodes and scored on the test ones: a policy that does not beat it has
                       not learnt to use what it observes (`search_open_loop`).

Share of the room a planner captures: (Random − planner) / (Random − floor); over 1 where a planner gets
below the floor: the floor is "not a bound here" (its search missed a better placement).
"""
from __future__ import annotations

import numpy as np

from laeutils.core.progress import bar
from laeutils.planning.env import CartographyVecEnv
from laeutils.planning.planners import Planner
from laeutils.planning.sensors import local_moves


def _greedy(env: CartographyVecEnv, start: np.ndarray, candidates_for, truth: np.ndarray,
            stack_unplaced: bool = False) -> np.ndarray:
    """UAV by UAV, the candidate cell with the lowest error given the others. start [n, M, 2]; ties -> first.
    stack_unplaced: the UAVs not placed yet sit on the candidate too (they add no coverage), else at start."""
    chosen = start.copy()
    n = len(chosen)
    for i in range(env.n_uavs):
        cand = candidates_for(chosen[:, i])  # [n, C, 2]
        c = cand.shape[1]
        trial = np.repeat(chosen[:, None], c, axis=1)
        if stack_unplaced:
            trial[:, :, i:] = cand[:, :, None]
        else:
            trial[:, :, i] = cand
        err = env.reconstruction_error(trial.reshape(n * c, env.n_uavs, 2), np.repeat(truth, c, axis=0))[0].reshape(n, c)
        chosen[:, i] = cand[np.arange(n), err.argmin(axis=1)]
    return chosen


class OneStepOracle(Planner):
    """Ground-truth one-step lookahead within the move limit (see the module docstring). Needs the env's truth."""

    name = "One-step oracle (ground truth)"
    slug = "oracle"

    field_offset = 1  # the moves are scored on the truth of slot t + field_offset (t: the slot just sensed)

    def __init__(self, moves_per_axis: int | None = None):
        """moves_per_axis: candidate moves per axis spread evenly over ±max_move (cost ∝ its square);
        None, or at least 2·max_move + 1, tries every move."""
        if moves_per_axis is not None and (not isinstance(moves_per_axis, (int, np.integer)) or moves_per_axis < 2):
            raise ValueError(f"moves_per_axis={moves_per_axis!r} must be an integer >= 2 or None (every move)")
        self.moves_per_axis = moves_per_axis

    def candidate_moves(self, max_move: int) -> np.ndarray:
        """[C, 2] (d_row, d_col) cells, ordered by |d_row| + |d_col| (ties in the search go to the smallest move)."""
        k = self.moves_per_axis
        axis = np.arange(-max_move, max_move + 1) if k is None or k >= 2 * max_move + 1 \
            else np.unique(np.round(np.linspace(-max_move, max_move, k)).astype(int))
        moves = np.array([(dr, dc) for dr in axis for dc in axis])
        return moves[np.argsort(np.abs(moves).sum(axis=1), kind="stable")]

    def act(self, env: CartographyVecEnv, obs, rng):
        m, (h, w) = env.max_move, env.shape
        moves = self.candidate_moves(m)

        def candidates(pos):  # [n, 2] -> [n, C, 2]
            return np.clip(pos[:, None] + moves[None], 0, [h - 1, w - 1])

        truth = np.asarray(env.maps[env.episodes, env.t + self.field_offset], np.float64)
        chosen = _greedy(env, env.positions, candidates, truth)
        return (chosen - env.positions) / m


class PresentFieldOracle(OneStepOracle):
    """OneStepOracle scored on the present slot's truth (the field the UAVs have just sensed in part): each UAV in
    turn takes the move whose sensed map of slot t reconstructs slot t best. Needs the env's truth."""

    name = "Present-field oracle (ground truth)"
    slug = "present_oracle"
    field_offset = 0


class OpenLoop(Planner):
    """A fixed move sequence [n_T − 1, M, 2] (cells), flown in every episode whatever it observes."""

    name = "Open loop (best fixed moves, training split)"
    slug = "open_loop"

    def __init__(self, moves: np.ndarray):
        self.moves = np.asarray(moves, np.int64)

    def act(self, env: CartographyVecEnv, obs, rng):
        if len(self.moves) != env.n_slots - 1 or self.moves.shape[1] != env.n_uavs:
            raise ValueError(f"open-loop moves {list(self.moves.shape)} do not fit {env.n_slots} slots and "
                             f"{env.n_uavs} UAVs")
        if np.abs(self.moves).max(initial=0) > env.max_move:
            raise ValueError(f"open-loop moves exceed max_move = {env.max_move} cells")
        return np.broadcast_to(self.moves[env.t] / env.max_move, env.positions.shape).astype(np.float64)


def search_open_loop(env: CartographyVecEnv, episodes, progress: bool = True) -> np.ndarray:
    """The open-loop yardstick's moves [n_T − 1, M, 2]: slot by slot, each UAV in turn takes the move (within
    ±max_move, clipped to the grid) with the lowest mean E_t over `episodes` (a reconstruction of slot t depends
    on the cells sensed in slot t only), the others at their chosen cells. Costs (n_T − 1) · M ·
    (2·max_move + 1)² · len(episodes) reconstructions."""
    episodes = np.asarray(episodes)
    n, (h, w), moves = len(episodes), env.shape, local_moves(env.max_move)
    pos = env.init.copy()
    out = np.zeros((env.n_slots - 1, env.n_uavs, 2), np.int64)
    for t in bar(range(1, env.n_slots), desc="open-loop yardstick: slots", disable=not progress):
        truth = np.asarray(env.maps[episodes, t], np.float64)
        new = pos.copy()
        for i in range(env.n_uavs):
            cand = np.clip(pos[i] + moves, 0, [h - 1, w - 1])                     # [C, 2], staying first
            trial = np.repeat(new[None], len(cand), axis=0)
            trial[:, i] = cand
            err = env.reconstruction_error(np.repeat(trial, n, axis=0), np.tile(truth, (len(cand), 1, 1, 1)))[0]
            new[i] = cand[int(err.reshape(len(cand), n).mean(axis=1).argmin())]
        out[t - 1], pos = new - pos, new
    return out


def refine(env: CartographyVecEnv, chosen: np.ndarray, truth: np.ndarray, radius: int, sweeps: int) -> np.ndarray:
    """Coordinate descent: each UAV in turn takes its best cell within ±radius (staying wins ties), for up to
    `sweeps` sweeps or until no UAV moves. chosen [n, M, 2]; with a deterministic reward the error never rises."""
    h, w = env.shape
    moves = local_moves(radius)
    for _ in range(sweeps):
        new = _greedy(env, chosen, lambda pos: np.clip(pos[:, None] + moves[None], 0, [h - 1, w - 1]), truth)
        if (new == chosen).all():
            break
        chosen = new
    return chosen


def placement_floor(env: CartographyVecEnv, episodes, candidate_step: int, refine_radius: int = 0,
                    refine_sweeps: int = 0, progress: bool = True) -> dict:
    """Per-slot errors [E, n_T] (dB²) of the placements found anywhere (see the module docstring) and their sum
    per episode. The coarse search tries a grid of cells every `candidate_step` cells (offset step // 2) plus
    the start cells: n_T · M · ((H / step)² + M) reconstructions per episode; each refinement sweep adds
    n_T · M · (2·refine_radius + 1)²."""
    for name, v, lo in (("candidate_step", candidate_step, 1), ("refine_radius", refine_radius, 0),
                        ("refine_sweeps", refine_sweeps, 0)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < lo:
            raise ValueError(f"{name}={v!r} must be an integer >= {lo} (cells)" if name != "refine_sweeps"
                             else f"{name}={v!r} must be an integer >= {lo}")
    episodes = np.asarray(episodes)
    h, w = env.shape
    grid = np.stack(np.meshgrid(np.arange(candidate_step // 2, h, candidate_step),
                                np.arange(candidate_step // 2, w, candidate_step), indexing="ij"), -1).reshape(-1, 2)
    grid = np.unique(np.concatenate([env.init, grid]), axis=0)
    n = len(episodes)
    errors = np.zeros((n, env.n_slots))
    placements = np.zeros((n, env.n_slots, env.n_uavs, 2), np.int64)
    for t in bar(range(env.n_slots), desc=f"placement floor: slots ({len(grid)} candidate cells)", disable=not progress):
        truth = np.asarray(env.maps[episodes, t], np.float64)
        start = np.repeat(env.init[None], n, axis=0)
        coarse = _greedy(env, start, lambda pos: np.broadcast_to(grid, (len(pos), *grid.shape)), truth,
                         stack_unplaced=True)
        both = env.reconstruction_error(np.concatenate([start, coarse]), np.concatenate([truth, truth]))[0]
        chosen = np.where((both[n:] < both[:n])[:, None, None], coarse, start)
        chosen = refine(env, chosen, truth, refine_radius, refine_sweeps) if refine_radius and refine_sweeps else chosen
        errors[:, t], placements[:, t] = env.reconstruction_error(chosen, truth)[0], chosen
    return {"per_slot_mse": errors, "cumulative_mse": errors.sum(axis=1),
            "cumulative_mse_mean": float(errors.sum(axis=1).mean()), "placements": placements,
            "candidate_step": int(candidate_step), "refine_radius": int(refine_radius),
            "refine_sweeps": int(refine_sweeps)}


def room_captured(random: float, planner: float, floor: float) -> float:
    """(Random − planner) / (Random − floor): 0 = no better than random moves, 1 = the placement floor;
    over 1: the planner got below the floor, which is then not a bound here."""
    if random - floor <= 0:
        raise ValueError(f"no room: Random {random} is not above the floor {floor}")
    return (random - planner) / (random - floor)


def room_share(random: float, planner, floor: float):
    """room_captured, or None where there is no planner or no room (the floor's search not below Random)."""
    if planner is None or random - floor <= 0:
        return None
    return room_captured(random, planner, floor)


MIN_ROOM = 0.02  # a share of a room below 2 % of Random is a ratio of two small differences: not reported


def room_share_reported(random: float, planner: float, floor: float) -> float | None:
    """(Random − planner) / (Random − floor), or None where the room is below MIN_ROOM of Random."""
    return None if random - floor < MIN_ROOM * random else room_share(random, planner, floor)
