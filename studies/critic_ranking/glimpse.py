"""A move scorer that looks where the move lands: a full-resolution glimpse of the state (issue 24, an experiment).

The MADDPG critic (`networks.Critic`) sees the state pooled by 4 (16 × 16 cells for 64 × 64) and then reduced by
its CNN to a 2 × 2 grid; a move of at most max_move = 2 cells is half a pooled cell. Whatever it learns about
a move must come from the move and the UAV's coordinates as numbers beside a map summary. This scorer reads the
state around the post-move position instead:

    d_i = p_i + a_i · max_move                          UAV i's post-move cell (continuous; p_i its cell now)
    G_i = S(d_i + u), u ∈ {−r, …, r}²                   a (2r+1)² window of the full-resolution state S, bilinear
    A_i(s, a_i) = MLP([CNN(G_i), a_i, id_i, d_i / H])   one number per (state, move): a score of the move

It is smooth in a_i (bilinear sampling), so an actor can follow ∂A/∂a. The move-ranking ceiling
(`move_ceiling.py`) fits it, and the MLP critic, to counterfactual labels. MADDPG's `critic: glimpse` (its features
beside the MLP critic's inputs) and the actor's local view were tried in the planner and did not help; their code
left the package (README.md here says where it is).

    glimpse_channels(state)          the full-resolution channels a glimpse reads: [n, K, 4, H, W] -> [n, 2K+1, H, W]
    glimpse(state, dest, radius)     [B, N, C, 2r+1, 2r+1] windows of state [B, C, H, W] at dest [B, N, 2] (cells)
    GlimpseFeatures                  a small CNN over one window -> [B, 8 · width]
    GlimpseScorer                    the score above, for N candidate actions per state
"""
from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn


def glimpse_channels(state: np.ndarray) -> np.ndarray:
    """The environment's state [n, K, 4, H, W] (reconstruction, sensed cells, UAV positions, clock) -> the
    channels a glimpse reads [n, 2K + 1, H, W] float16: the K reconstructions, the K sensed masks and the latest
    positions of all UAVs (the clock is the same everywhere on the map: no local information)."""
    state = np.asarray(state)
    if state.ndim != 5 or state.shape[2] != 4:
        raise ValueError(f"state has shape {list(state.shape)}; expected [n, K, 4, H, W]")
    return np.concatenate([state[:, :, 0], state[:, :, 1], state[:, -1:, 2]], axis=1).astype(np.float16)


def glimpse(state: torch.Tensor, dest: torch.Tensor, radius: int) -> torch.Tensor:
    """Windows of `state` [B, C, H, W] centred on N points per row, dest [B, N, 2] (row, col in cells, any real
    value), 1 cell apart, bilinear, zero outside the grid -> [B, N, C, 2r+1, 2r+1]."""
    if state.ndim != 4 or dest.ndim != 3 or dest.shape[0] != state.shape[0] or dest.shape[2] != 2:
        raise ValueError(f"state {list(state.shape)} must be [B, C, H, W] and dest {list(dest.shape)} [B, N, 2]")
    (b, c, h, w), n, g = state.shape, dest.shape[1], 2 * radius + 1
    u = torch.arange(-radius, radius + 1, dtype=state.dtype, device=state.device)
    rows = (dest[..., 0, None, None] + u[:, None]).expand(-1, -1, g, g)  # [B, N, G, G]
    cols = (dest[..., 1, None, None] + u[None, :]).expand(-1, -1, g, g)
    grid = torch.stack([2 * cols / (w - 1) - 1, 2 * rows / (h - 1) - 1], dim=-1).reshape(b, n * g, g, 2)
    out = F.grid_sample(state, grid, mode="bilinear", padding_mode="zeros", align_corners=True)  # [B, C, N·G, G]
    return out.reshape(b, c, n, g, g).transpose(1, 2)


class GlimpseFeatures(nn.Module):
    """[B, C, G, G] windows -> [B, 8 · width]: a 3 × 3 conv, a stride-2 conv, average pooling to 2 × 2."""

    def __init__(self, in_ch: int, width: int = 16):
        super().__init__()
        self.dim = 8 * width
        self.net = nn.Sequential(nn.Conv2d(in_ch, width, 3, padding=1), nn.ReLU(),
                                 nn.Conv2d(width, 2 * width, 3, stride=2, padding=1), nn.ReLU(),
                                 nn.AdaptiveAvgPool2d(2), nn.Flatten())

    def forward(self, g):
        return self.net(g)


def _post_move(position: torch.Tensor, action: torch.Tensor, max_move: int, size: torch.Tensor) -> torch.Tensor:
    """The post-move cell p + a · max_move (cells), clipped to the grid [0, size] as a step clips it."""
    return torch.minimum((position + action * max_move).clamp(min=0), size)


class GlimpseScorer(nn.Module):
    """A_i(s, a_i) of N candidate actions per state: state [B, C, H, W] full resolution, position [B, 2] cells
    (before the move), actions [B, N, 2] in [−1, 1], agent id [B, M] one-hot -> [B, N]. The post-move cell is
    clipped to the grid, as a step clips it."""

    def __init__(self, in_ch: int, n_agents: int, grid: tuple[int, int], max_move: int, radius: int = 6,
                 width: int = 16, hidden: int = 64):
        super().__init__()
        self.max_move, self.radius = max_move, radius
        self.register_buffer("size", torch.tensor([grid[0] - 1, grid[1] - 1], dtype=torch.float32))
        self.cnn = GlimpseFeatures(in_ch, width)
        self.mlp = nn.Sequential(nn.Linear(self.cnn.dim + 2 + n_agents + 2, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, state: torch.Tensor, position: torch.Tensor, actions: torch.Tensor,
                agent_id: torch.Tensor) -> torch.Tensor:
        dest = _post_move(position[:, None], actions, self.max_move, self.size)
        g = glimpse(state, dest, self.radius)  # [B, N, C, G, G]
        b, n = dest.shape[:2]
        feat = self.cnn(g.flatten(0, 1)).reshape(b, n, -1)
        ids = agent_id[:, None].expand(-1, n, -1)
        return self.mlp(torch.cat([feat, actions, ids, dest / self.size], dim=2)).squeeze(-1)
