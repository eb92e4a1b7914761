"""What a learned planner is doing while it trains: the signs of a collapsed policy, logged every iteration.

    rollout_stats(noiseless, pretanh, executed, max_move)   one iteration's actions -> diagnostics/* values
    value_stats(q, returns)                                 Q(s, a) beside the realised discounted return
    collapse_flags(row)                                     the warnings a row raises (empty: nothing wrong seen)
    curve_rows(log) / write_csv(path, log)                  the log as CSV rows, written atomically (a live log)

Shapes: noiseless, pretanh, executed [S, n, M, A] (S slots stepped, n episodes, M UAVs, A = 2 axes); actions in
[−1, 1], moves rint(a · max_move) cells.
"""
from __future__ import annotations

import csv
import io as sysio
from pathlib import Path

import numpy as np

from laeutils.core.io import atomic_write_text

SATURATED = 0.99          # |a| above this: the tanh is saturated (its derivative < 0.02)
FLAG_SATURATED = 0.5      # a share of saturated actions above this is flagged
FLAG_STD = 1e-3           # an action std across episodes below this, in some slot, is flagged (state-independent)


def rollout_stats(noiseless: np.ndarray, pretanh: np.ndarray, executed: np.ndarray, max_move: int) -> dict:
    """Saturation, state dependence and executed exploration of one iteration's actions (see the module docstring).

    action_std_min_slot: the smallest, over slots, of the std across episodes of the noiseless actions (mean over
    UAVs and axes); 0 in every slot means one move per slot whatever the state. distinct_move_sequences: how many of
    the n episodes flew different executed move sequences. executed_differs_share: the share of executed UAV moves
    that differ from the noiseless policy's move (exploration that crosses a rounding threshold)."""
    noiseless, executed = np.asarray(noiseless), np.asarray(executed)
    if noiseless.ndim != 4 or min(noiseless.shape) < 1 or executed.shape != noiseless.shape:
        raise ValueError(f"rollout_stats needs the actions of at least one slot, episode and UAV as [slots, episodes, "
                         f"M, 2], got noiseless {list(noiseless.shape)} and executed {list(executed.shape)}")
    moves = np.rint(np.clip(executed, -1, 1) * max_move).astype(np.int64)
    policy_moves = np.rint(np.clip(noiseless, -1, 1) * max_move).astype(np.int64)
    per_slot_std = noiseless.std(axis=1).mean(axis=(1, 2)) if noiseless.shape[1] > 1 else np.zeros(len(noiseless))
    sequences = {m.tobytes() for m in np.moveaxis(moves, 1, 0)}
    return {"diagnostics/saturated_share": float((np.abs(noiseless) > SATURATED).mean()),
            "diagnostics/mean_abs_pretanh": float(np.abs(pretanh).mean()),
            "diagnostics/action_std_min_slot": float(per_slot_std.min()),
            "diagnostics/action_std_mean": float(per_slot_std.mean()),
            "diagnostics/distinct_move_sequences": len(sequences),
            "diagnostics/executed_differs_share": float((moves != policy_moves).any(axis=-1).mean())}


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """rewards [S, n] -> G_t = Σ_k γ^k r_{t+k} to the episode's end [S, n] (the last slot terminates)."""
    out = np.zeros_like(np.asarray(rewards, np.float64))
    g = np.zeros(out.shape[1:])
    for t in range(len(out) - 1, -1, -1):
        g = rewards[t] + gamma * g
        out[t] = g
    return out


def value_stats(q: np.ndarray, returns: np.ndarray) -> dict:
    """Q(s_t, a_t) of the executed transitions beside their realised discounted returns ([S, n] each)."""
    q, g = np.asarray(q, float), np.asarray(returns, float)
    return {"diagnostics/q_mean": float(q.mean()), "diagnostics/return_mean": float(g.mean()),
            "diagnostics/q_minus_return": float((q - g).mean()),
            "diagnostics/q_return_rmse": float(np.sqrt(((q - g) ** 2).mean()))}


def collapse_flags(row: dict) -> list[str]:
    """The warnings of one log row: saturated actions, a state-independent policy, one flown trajectory, no
    executed exploration. Keys absent from the row raise nothing."""
    out = []
    sat = row.get("diagnostics/saturated_share")
    if sat is not None and sat > FLAG_SATURATED:
        out.append(f"saturated: {sat:.0%} of the noiseless actions have |a| > {SATURATED}")
    std = row.get("diagnostics/action_std_min_slot")
    if std is not None and std < FLAG_STD:
        out.append(f"state-independent: in some slot the action std across episodes is {std:.1e} < {FLAG_STD}")
    seq = row.get("diagnostics/distinct_move_sequences")
    if seq is not None and seq <= 1:
        out.append("one trajectory: every episode of the iteration flew the same executed moves")
    diff = row.get("diagnostics/executed_differs_share")
    if diff is not None and diff == 0 and row.get("charts/explore_sigma", 0) > 0:
        out.append("no executed exploration: the noise never changes a move")
    return out


def curve_rows(log: list[dict]) -> list[dict]:
    """The training log as table rows: every row with every key (None before the first update has losses to log),
    '/' in the CleanRL-style keys replaced by '_' (CSV column names)."""
    keys = list(dict.fromkeys(k for row in log for k in row))
    return [{k.replace("/", "_"): row.get(k) for k in keys} for row in log]


def write_csv(path: Path, log: list[dict]) -> None:
    """The log as CSV (curve_rows), written atomically: read it while the run trains (`dvc plots show`)."""
    rows = curve_rows(log)
    buf = sysio.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    atomic_write_text(Path(path), buf.getvalue())
