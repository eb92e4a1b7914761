"""The planners' networks: state encoders, actors (deterministic or diffusion head) and the centralised critic.

Inputs are the environment's pooled observations (`pool`): per agent o [B, K, C, h, w] (K past slots),
the global state s [B, K, C_s, h, w]. Agents share parameters and get their one-hot id [B, M].

    SlotCNN                       one slot [B, C, h, w] -> [B, D]
    LatestSlotEncoder             MADDPG-CNN (the paper's "CNN"): the latest slot only
    TemporalAttentionEncoder      MADP / CNN-Attention: a CNN per slot, a temporal sin-cos position table
                                  (Eq. sinusoid) and self-attention across the K slots (Eqs. attn, mha)
    Actor(encoder, head)          head = "deterministic" (tanh MLP) or "diffusion" (DiffusionHead, T steps)
    Critic                        Q_i(s, a_1..a_M): a CNN over the K stacked state slots, the joint action, id i
"""
from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from laeutils.planning.diffusion import DiffusionHead
from laeutils.reconstruction.recmae import sincos_table

# observation channels that are one-hot positions (max-pooled so a UAV never vanishes)
POSITION_CHANNELS = (2, 3)


def pool(x: np.ndarray, factor: int, position_channels=POSITION_CHANNELS) -> np.ndarray:
    """Average-pool the last two axes by `factor` (max-pool the position channels, axis −3). float32.
    torch's pooling kernels: 4x faster here than numpy's reductions over a reshaped array (the averages
    agree to float32 rounding, ~1e-7)."""
    if factor == 1:
        return np.asarray(x, np.float32)
    *lead, c, h, w = x.shape
    if h % factor or w % factor:
        raise ValueError(f"pool factor {factor} must divide the grid {h} x {w}")
    t = torch.from_numpy(np.ascontiguousarray(x, np.float32)).reshape(-1, c, h, w)
    out = F.avg_pool2d(t, factor)
    pos = [ch for ch in position_channels if ch < c]
    if pos:
        out[:, pos] = F.max_pool2d(t[:, pos], factor)
    return out.reshape(*lead, c, h // factor, w // factor).numpy()


class SlotCNN(nn.Module):
    """[B, C, h, w] -> [B, D]: two stride-2 convs, global average pooling, a linear layer."""

    def __init__(self, in_ch: int, width: int, dim: int):
        super().__init__()
        self.net = nn.Sequential(nn.Conv2d(in_ch, width, 3, stride=2, padding=1), nn.ReLU(),
                                 nn.Conv2d(width, 2 * width, 3, stride=2, padding=1), nn.ReLU(),
                                 nn.AdaptiveAvgPool2d(2), nn.Flatten(), nn.Linear(8 * width, dim), nn.ReLU())

    def forward(self, x):
        return self.net(x)


class LatestSlotEncoder(nn.Module):
    """o [B, K, C, h, w] -> [B, D] from the latest slot (index −1) only."""

    def __init__(self, in_ch: int, width: int, dim: int, history: int):
        super().__init__()
        self.cnn, self.dim = SlotCNN(in_ch, width, dim), dim

    def forward(self, o):
        return self.cnn(o[:, -1])


class TemporalAttentionEncoder(nn.Module):
    """o [B, K, C, h, w] -> [B, D]: SlotCNN per slot + sin-cos temporal positions, one self-attention block
    over the K slots; the latest slot's output token is the state feature."""

    def __init__(self, in_ch: int, width: int, dim: int, history: int, heads: int = 2):
        super().__init__()
        self.cnn, self.dim = SlotCNN(in_ch, width, dim), dim
        self.register_buffer("pos", sincos_table(history, dim)[None], persistent=False)
        self.attn = nn.TransformerEncoderLayer(dim, heads, 2 * dim, dropout=0.0, batch_first=True, norm_first=True)

    def forward(self, o):
        b, k = o.shape[:2]
        z = self.cnn(o.flatten(0, 1)).reshape(b, k, -1) + self.pos[:, :k]
        return self.attn(z)[:, -1]


ENCODERS = {"cnn": LatestSlotEncoder, "attention": TemporalAttentionEncoder}
ACTOR_HEADS = ("deterministic", "diffusion")


class Actor(nn.Module):
    """π(o_i, i[, c]) -> a_i in [−1, 1]^A. head: "deterministic" or "diffusion" (kwargs: steps, hidden).
    coord_dim: width of an extra input of UAV coordinates (every agent's (row, col) / grid size, in agent
    order; 0 = none), given beside the encoder's features because pooling blurs positions."""

    def __init__(self, encoder: nn.Module, n_agents: int, action_dim: int, head: str, hidden: int, steps: int = 6,
                 coord_dim: int = 0):
        super().__init__()
        self.encoder, self.n_agents, self.head_kind, self.coord_dim = encoder, n_agents, head, coord_dim
        feat = encoder.dim + n_agents + coord_dim
        if head == "deterministic":  # the tanh is applied in forward, so the pre-tanh value can be read
            self.head = nn.Sequential(nn.Linear(feat, hidden), nn.ReLU(), nn.Linear(hidden, action_dim))
        elif head == "diffusion":
            self.head = DiffusionHead(feature_dim=feat, action_dim=action_dim, steps=steps, hidden=hidden)
        else:
            raise ValueError(f"actor head {head!r} must be one of {list(ACTOR_HEADS)}")

    def features(self, o: torch.Tensor, agent_id: torch.Tensor, coords: torch.Tensor | None = None) -> torch.Tensor:
        """o [B, K, C, h, w], agent_id [B, M], coords [B, coord_dim] -> the head's input [B, D + M + coord_dim]."""
        parts = [self.encoder(o), agent_id]
        if self.coord_dim:
            parts.append(coords)
        return torch.cat(parts, dim=1)

    def pretanh(self, o: torch.Tensor, agent_id: torch.Tensor, coords: torch.Tensor | None = None,
                differentiable: bool = True, generator: torch.Generator | None = None) -> torch.Tensor:
        """o [B, K, C, h, w], agent_id [B, M] one-hot, coords [B, coord_dim] -> the action before its tanh [B, A]."""
        h = self.features(o, agent_id, coords)
        if self.head_kind == "deterministic":
            return self.head(h)
        return self.head.sample_pretanh(h, differentiable=differentiable, generator=generator)

    def forward(self, o: torch.Tensor, agent_id: torch.Tensor, coords: torch.Tensor | None = None,
                differentiable: bool = True, generator: torch.Generator | None = None) -> torch.Tensor:
        """-> actions [B, A] = tanh(pretanh)."""
        return torch.tanh(self.pretanh(o, agent_id, coords, differentiable, generator))


class Critic(nn.Module):
    """Q_i(s, a_1..a_M[, c]): s [B, K, C_s, h, w], joint action [B, M, A], agent id [B, M], coordinates
    [B, coord_dim] (every UAV's, in agent order: the state's position channel sums the UAVs) -> [B]."""

    def __init__(self, state_ch: int, history: int, n_agents: int, action_dim: int, width: int, dim: int, hidden: int,
                 coord_dim: int = 0):
        super().__init__()
        self.coord_dim = coord_dim
        self.cnn = SlotCNN(state_ch * history, width, dim)
        self.mlp = nn.Sequential(nn.Linear(dim + n_agents * action_dim + n_agents + coord_dim, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, s: torch.Tensor, joint_action: torch.Tensor, agent_id: torch.Tensor,
                coords: torch.Tensor | None = None) -> torch.Tensor:
        parts = [self.cnn(s.flatten(1, 2)), joint_action.flatten(1), agent_id]
        if self.coord_dim:
            parts.append(coords)
        return self.mlp(torch.cat(parts, dim=1)).squeeze(1)
