"""Does a trained actor's move depend on the state? A probe at fixed noise (issue 24).

MADP's move is a DDPM sample: two states get different moves either because the actor tells them apart or
because their noise differs. Drawing the *same* noise for every state separates the two:

    fixed_noise_pretanh(actor, o, ids, coords, seeds)   pre-tanh actions [K, B, A], noise draw k shared by all B states
    state_dependence(pretanh, max_move)                 the spread across states (at fixed noise) beside the spread
                                                        across noise draws (at a fixed state), in actions and moves

Shapes: o [B, K_hist, C, h, w] pooled observations, ids [B, M] one-hot agent ids, coords [B, 2M] or None;
K noise draws; A = 2 axes; actions in [−1, 1], moves rint(a · max_move) cells. A deterministic actor has K = 1.
"""
from __future__ import annotations

import numpy as np
import torch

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
