"""A critic that sees where each move takes the UAVs on the state's map (issue 24, an experiment).

The critic probe (`studies/critic_ranking/critic_probe.py`) found that the trained critics rank one UAV's moves almost
independently of the next slot's error, even at the last move, whose target is that error alone. The
critic of `networks.Critic` meets the move only after the state's CNN has pooled the map to a 2 × 2 grid:
it gets the move and the UAV's coordinates as numbers beside a map summary, and must learn from them where on
the map the footprint lands. This critic draws the post-move positions onto the pooled map instead:

    p_j = c_j + a_j · max_move / (H − 1)                    post-move position of UAV j, in [0, 1]² (unclipped)
    b_j(x) = exp(−|x − p_j|² / (2σ²))                       a Gaussian bump per UAV on the pooled cell centres x
    channels: b_i (the UAV whose Q this is) and Σ_{j≠i} b_j  appended to the state's channels before the CNN

so the CNN can weigh each footprint against the reconstruction and the sensed cells where they overlap. The
bumps are smooth in a, so the actor's gradient ∂Q/∂a flows through them. σ = max(footprint / 2, pool) cells,
at least one pooled cell, so that a bump never falls between two cell centres.

Not used by any pipeline stage: `python -m studies.planner_recipe.planner_recipe --critic spatial` swaps it into a trainer
(`use_spatial_critic`) before its first update.
"""
from __future__ import annotations

import copy

import torch
from torch import nn

from laeutils.planning.networks import SlotCNN


class SpatialCritic(nn.Module):
    """Q_i(s, a_1..a_M, c): s [B, K, C_s, h, w] (pooled by `pool` from an H × W grid), joint action [B, M, A],
    agent id [B, M] one-hot, coordinates [B, 2M] in [0, 1] (every UAV's, agent order) -> [B]."""

    def __init__(self, state_ch: int, history: int, n_agents: int, action_dim: int, width: int, dim: int, hidden: int,
                 grid: tuple[int, int], pool: int, max_move: int, footprint: int):
        super().__init__()
        if action_dim != 2:
            raise ValueError(f"action_dim={action_dim}: the spatial critic draws 2-D moves (d_row, d_col)")
        h, w = grid[0] // pool, grid[1] // pool
        self.m = n_agents
        self.register_buffer("move_scale", torch.tensor([max_move / (grid[0] - 1), max_move / (grid[1] - 1)]))
        self.register_buffer("rows", ((torch.arange(h) + 0.5) * pool - 0.5) / (grid[0] - 1))  # pooled cell centres
        self.register_buffer("cols", ((torch.arange(w) + 0.5) * pool - 0.5) / (grid[1] - 1))
        self.sigma = max(footprint / 2, pool) / (max(grid) - 1)
        self.cnn = SlotCNN(state_ch * history + 2, width, dim)
        self.mlp = nn.Sequential(nn.Linear(dim + n_agents * action_dim + n_agents + 2 * n_agents, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def bumps(self, joint_action: torch.Tensor, coords: torch.Tensor) -> torch.Tensor:
        """[B, M, h, w]: one Gaussian bump per UAV at its post-move position."""
        b = joint_action.shape[0]
        p = coords.reshape(b, self.m, 2) + joint_action * self.move_scale
        d2 = (self.rows[None, None, :, None] - p[..., 0, None, None]) ** 2 + \
             (self.cols[None, None, None, :] - p[..., 1, None, None]) ** 2
        return torch.exp(-d2 / (2 * self.sigma ** 2))

    def forward(self, s: torch.Tensor, joint_action: torch.Tensor, agent_id: torch.Tensor,
                coords: torch.Tensor | None = None) -> torch.Tensor:
        if coords is None:
            raise ValueError("the spatial critic needs the UAVs' coordinates (position_inputs=True)")
        bumps = self.bumps(joint_action, coords)
        own = (bumps * agent_id[..., None, None]).sum(dim=1, keepdim=True)
        others = (bumps * (1 - agent_id)[..., None, None]).sum(dim=1, keepdim=True)
        x = torch.cat([s.flatten(1, 2), own, others], dim=1)
        parts = [self.cnn(x), joint_action.flatten(1), agent_id, coords]
        return self.mlp(torch.cat(parts, dim=1)).squeeze(1)


def use_spatial_critic(agent, grid: tuple[int, int], max_move: int, footprint: int) -> None:
    """Replace an untrained MADDPG agent's critics (and their targets and optimiser) by SpatialCritics of the
    same widths. Call before the first update."""
    if agent.updates:
        raise RuntimeError(f"the agent has made {agent.updates} updates: swap the critic before training")
    cfg, old = agent.cfg, agent.critic
    if not cfg.position_inputs:
        raise ValueError("use_spatial_critic needs position_inputs=True (the bumps start at the UAVs' coordinates)")
    in_ch = old.cnn.net[0].in_channels
    critics = nn.ModuleList(SpatialCritic(in_ch, 1, agent.m, agent.action_dim, cfg.width, cfg.dim, cfg.hidden, grid,
                                          cfg.pool, max_move, footprint) for _ in agent.critics)
    agent.critics, agent.critics_t = critics, copy.deepcopy(critics)
    for p in agent.critics_t.parameters():
        p.requires_grad_(False)
    agent.opt_critic = torch.optim.AdamW(agent.critics.parameters(), lr=cfg.lr_critic, weight_decay=0.0)
