"""How much of a RecMAE reward is noise, and what that noise costs a planner choosing one UAV's move.

Under Algorithm 1 a reconstruction drops a random share r_patch of its tokens, so the error E_t (dB²) of a
placement is a random variable; the reward a planner should follow is its expectation over the draws.
For one case (an episode's slot, a placement of the UAVs, one UAV) the study scores the UAV's
(2·max_move + 1)² moves, the others fixed:

    expected[c]   E_t of move c averaged over `held_out` independent shared draws (the yardstick)
    noise         std over those draws of one move's E_t, averaged over the moves       (dB²)
    local signal  std over the moves of `expected`                                      (dB²)
    cost[o]       expected[move option o picks] − min(expected): what choosing by o costs (dB² per UAV step)

An option is a way of scoring the moves: a reconstructor (one shared draw, the mean of K shared draws, no
patch mask, ...), or any callable (positions [C, M, 2], truth [T, H, W]) -> E_t [C]. The held-out draws are
seeded apart from every option's, so an option never selects on the noise the yardstick is measured with.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from laeutils.planning.env import CartographyVecEnv

Scorer = Callable[[np.ndarray, np.ndarray], np.ndarray]


def moves(max_move: int) -> np.ndarray:
    """[C, 2] every (d_row, d_col) move within ±max_move cells, C = (2·max_move + 1)²."""
    axis = np.arange(-max_move, max_move + 1)
    return np.array([(dr, dc) for dr in axis for dc in axis])


def trial_positions(env: CartographyVecEnv, positions: np.ndarray, uav: int) -> np.ndarray:
    """positions [M, 2] -> [C, M, 2]: UAV `uav` moved by each move (clipped to the grid), the others fixed."""
    h, w = env.shape
    trial = np.repeat(positions[None], len(moves(env.max_move)), axis=0)
    trial[:, uav] = np.clip(positions[uav] + moves(env.max_move), 0, [h - 1, w - 1])
    return trial


def scorer(env: CartographyVecEnv, reconstructor) -> Scorer:
    """E_t [C] of each trial placement [C, M, 2] on truth [T, H, W] dBm, reconstructed in one call."""
    def score(trial: np.ndarray, truth: np.ndarray) -> np.ndarray:
        saved, env.rec = env.rec, reconstructor
        try:
            return env.reconstruction_error(trial, np.repeat(np.asarray(truth, np.float64)[None], len(trial), 0))[0]
        finally:
            env.rec = saved
    return score


def study_case(trial: np.ndarray, truth: np.ndarray, held_out: list[Scorer], options: dict[str, Scorer]) -> dict:
    """One case: the yardstick's expected errors from the held-out scorers, and each option's choice and cost."""
    draws = np.stack([s(trial, truth) for s in held_out])        # [H, C]
    expected = draws.mean(axis=0)
    out = {"expected_db2": expected.tolist(), "noise_db2": float(draws.std(axis=0, ddof=1).mean()),
           "local_signal_db2": float(expected.std(ddof=1)),
           "yardstick_se_db2": float((draws - draws.mean(axis=1, keepdims=True)).std(axis=0, ddof=1).mean()
                                     / np.sqrt(len(held_out))),
           "cost_db2": {}, "own_local_signal_db2": {}}
    for name, score in options.items():
        own = score(trial, truth)
        out["cost_db2"][name] = float(expected[int(np.argmin(own))] - expected.min())
        out["own_local_signal_db2"][name] = float(np.std(own, ddof=1))
    return out


def summarise(cases: list[dict], stay_expected: dict[tuple, list[float]]) -> dict:
    """Means over the cases (± standard error) and the global signal: the std of the stay move's expected error
    over the placements of the same slot, averaged over the slots (stay_expected: (episode, slot) -> values)."""
    def mean_se(values):
        v = np.asarray(values, float)
        return {"mean": float(v.mean()), "se": float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else 0.0}

    names = list(cases[0]["cost_db2"])
    return {"cases": len(cases),
            "noise_db2": mean_se([c["noise_db2"] for c in cases]),
            "local_signal_db2": mean_se([c["local_signal_db2"] for c in cases]),
            "yardstick_se_db2": mean_se([c["yardstick_se_db2"] for c in cases]),
            "global_signal_db2": float(np.mean([np.std(v, ddof=1) for v in stay_expected.values()])),
            "cost_db2": {n: mean_se([c["cost_db2"][n] for c in cases]) for n in names},
            "own_local_signal_db2": {n: mean_se([c["own_local_signal_db2"][n] for c in cases]) for n in names}}


def choose(summary: dict, candidates: list[str], share: float = 0.1) -> str | None:
    """The first option in `candidates` whose mean cost is under `share` of the local signal, else None."""
    limit = share * summary["local_signal_db2"]["mean"]
    return next((n for n in candidates if summary["cost_db2"][n]["mean"] < limit), None)
