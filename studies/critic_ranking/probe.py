"""Does a trained actor's move depend on the state? A probe at fixed noise (issue 24).

MADP's move is a DDPM sample: two states get different moves either because the actor tells them apart or
because their noise differs. Drawing the *same* noise for every state separates the two:

    fixed_noise_pretanh(actor, o, ids, coords, seeds)   pre-tanh actions [K, B, A], noise draw k shared by all B states
    state_dependence(pretanh, max_move)                 the spread across states (at fixed noise) beside the spread
                                                        across noise draws (at a fixed state), in actions and moves

Shapes: o [B, K_hist, C, h, w] pooled observations, ids [B, M] one-hot agent ids, coords [B, 2M] or None;
K noise draws; A = 2 axes; actions in [−1, 1], moves rint(a · max_move) cells. A deterministic actor has K = 1.

Does the critic rank one UAV's moves as the ground truth does? Scored on the states a policy meets:

    candidate_errors(env, moves, i, cand)    E_{t+1} [n, C] (dB²) of each candidate move of UAV i, the others fixed
                                             (cand: e.g. sensors.local_moves(max_move), every move)
    critic_values(agent, s, a, c, i, cand)   Q_i(s, a with a_i = candidate) [n, C] from the critic the actor follows
                                             (f: the glimpse critic's full-resolution channels)
    move_agreement(q, err, chosen)           rank correlation, top-1 agreement and regrets (dB²) of the critic's
                                             best move, the policy's move and a uniform pick, against the best move

The truth here is one step ahead (the next slot's error, which the learning reward is an affine function of):
the critic values the rest of the episode too, so a perfect critic need not agree everywhere; a critic whose
ranking is unrelated to the next slot's error gives the actor no signal to follow.
"""
from __future__ import annotations

import numpy as np
import torch
from scipy.stats import rankdata

from laeutils.planning.diffusion import DiffusionHead


def fixed_noise_pretanh(actor, o: torch.Tensor, ids: torch.Tensor, coords: torch.Tensor | None,
                        seeds) -> np.ndarray:
    """[K, B, A]: for each seed, one x_T and one z per reverse step (Eq. (denoise_update)), the same for all B rows."""
    with torch.no_grad():
        h = actor.features(o, ids, coords)
        head = actor.head
        if not isinstance(head, DiffusionHead):
            return head(h)[None].numpy()
        out = []
        for seed in seeds:
            gen = torch.Generator().manual_seed(int(seed))
            x = torch.randn(1, head.action_dim, generator=gen).expand(len(h), -1)
            for n in range(head.steps, 0, -1):
                z = torch.randn(1, head.action_dim, generator=gen).expand(len(h), -1)
                x = head.reverse_step(x, h, n, z)
            out.append(x.numpy())
        return np.stack(out)


def state_dependence(pretanh: np.ndarray, max_move: int) -> dict:
    """Spread of the actions a = tanh(pretanh) [K, B, A] across the B states and across the K noise draws.

    action_std_states: std over states at a fixed draw (mean over draws and axes): what the state decides.
    action_std_noise: std over draws at a fixed state (mean over states and axes; 0 for K = 1): what the noise decides.
    move_off_mode_share: the share of states whose move (cells) differs from the most common move of the same
    draw (mean over draws): 0 means one move whatever the state. distinct_moves: distinct moves across states,
    mean over draws. saturated_share: |a| > 0.99."""
    pretanh = np.asarray(pretanh, np.float64)
    if pretanh.ndim != 3:
        raise ValueError(f"pretanh has shape {pretanh.shape}; expected [K draws, B states, A axes]")
    a = np.tanh(pretanh)
    moves = np.rint(a * max_move).astype(np.int64)
    off, distinct = [], []
    for m in moves:  # one draw: [B, A]
        keys, counts = np.unique(m, axis=0, return_counts=True)
        off.append(1.0 - counts.max() / len(m))
        distinct.append(len(keys))
    return {"action_std_states": float(a.std(axis=1).mean()),
            "action_std_noise": float(a.std(axis=0).mean()) if len(a) > 1 else 0.0,
            "move_off_mode_share": float(np.mean(off)), "distinct_moves": float(np.mean(distinct)),
            "saturated_share": float((np.abs(a) > 0.99).mean()), "draws": len(a), "states": a.shape[1]}


def candidate_errors(env, moves: np.ndarray, i: int, cand: np.ndarray) -> np.ndarray:
    """E_{t+1} [n, C] dB² if UAV i flew candidate move c while the others fly `moves` [n, M, 2] (cells), from the
    env's current positions and slot t (clipped to the grid as a step would be). Costs n · C reconstructions."""
    n, c = len(env.positions), len(cand)
    (h, w), t = env.shape, env.t
    if t + 1 >= env.n_slots:
        raise ValueError(f"no next slot after slot {t} of {env.n_slots}")
    trial = np.repeat(np.asarray(moves, np.int64)[:, None], c, axis=1)  # [n, C, M, 2]
    trial[:, :, i] = cand[None]
    pos = np.clip(env.positions[:, None] + trial, 0, [h - 1, w - 1]).reshape(n * c, env.n_uavs, 2)
    truth = np.repeat(np.asarray(env.maps[env.episodes, t + 1], np.float64), c, axis=0)
    return env.reconstruction_error(pos, truth)[0].reshape(n, c)


def critic_values(agent, s: np.ndarray, a: np.ndarray, c: np.ndarray | None, i: int, cand_actions: np.ndarray) -> np.ndarray:
    """Q_i(s, a') [n, C] of the agent's first critic (the one its actor follows), a' = the joint action a [n, M, A]
    with UAV i's action replaced by each candidate [C, A]. s: the pooled state [n, K, 4, h, w]; c: coordinates
    [n, M, 2] or None."""
    n, cc = len(a), len(cand_actions)
    joint = np.repeat(np.asarray(a, np.float32)[:, None], cc, axis=1)
    joint[:, :, i] = cand_actions[None]
    with torch.no_grad():
        s_rep = torch.from_numpy(np.repeat(np.asarray(s, np.float32), cc, axis=0))
        c_rep = None if c is None else torch.from_numpy(np.repeat(np.asarray(c, np.float32), cc, axis=0))
        q = agent.q_all(agent.critic, s_rep, torch.from_numpy(joint.reshape(n * cc, *joint.shape[2:])), c_rep)
    return q[:, i].reshape(n, cc).numpy().astype(np.float64)


def move_agreement(q: np.ndarray, err: np.ndarray, chosen: np.ndarray | None = None) -> dict:
    """How the critic's values q [B, C] of C candidate moves rank them against their true errors err [B, C] (dB²).

    spearman: mean over states of the rank correlation of q with −err (1: the truth's order; 0: unrelated; states
    where every candidate has the same error are left out, `tied_states`). top1_share: the critic's best move is
    a best move. regret_*_db2: mean of err[pick] − min err for the critic's best move, the policy's move
    (`chosen` [B] candidate indices, if given) and a uniform pick (the mean over candidates). q_spread: mean
    max − min of q over the candidates (learning-reward units), err_spread_db2: the same for err."""
    q, err = np.asarray(q, np.float64), np.asarray(err, np.float64)
    if q.shape != err.shape or q.ndim != 2:
        raise ValueError(f"q {q.shape} and err {err.shape} must both be [B states, C candidates]")
    best = err.min(axis=1)
    live = err.max(axis=1) > best
    rq, re = rankdata(q[live], axis=-1), rankdata(-err[live], axis=-1)  # average ranks: ties share their mean
    rq, re = rq - rq.mean(axis=1, keepdims=True), re - re.mean(axis=1, keepdims=True)
    den = np.sqrt((rq ** 2).sum(axis=1) * (re ** 2).sum(axis=1))
    rho = np.where(den > 0, (rq * re).sum(axis=1) / np.where(den > 0, den, 1.0), 0.0)
    pick = q.argmax(axis=1)
    rows = np.arange(len(q))
    out = {"states": int(len(q)), "candidates": int(q.shape[1]), "tied_states": int((~live).sum()),
           "spearman": float(rho.mean()) if len(rho) else float("nan"),
           "top1_share": float((err[rows, pick] <= best).mean()),
           "regret_critic_db2": float((err[rows, pick] - best).mean()),
           "regret_uniform_db2": float((err.mean(axis=1) - best).mean()),
           "q_spread": float((q.max(axis=1) - q.min(axis=1)).mean()),
           "err_spread_db2": float((err.max(axis=1) - best).mean())}
    if chosen is not None:
        chosen = np.asarray(chosen, np.int64)
        if chosen.shape != (len(q),) or chosen.min(initial=0) < 0 or chosen.max(initial=0) >= q.shape[1]:
            raise ValueError(f"chosen must be [B] = [{len(q)}] candidate indices in [0, {q.shape[1]})")
        out["regret_policy_db2"] = float((err[rows, chosen] - best).mean())
        out["policy_is_critic_best_share"] = float((chosen == pick).mean())
    return out
