"""MADDPG with a pluggable actor (Section IV-B): MADP (temporal-attention encoder + DDPM head) and the
paper's baselines MADDPG-CNN and MADDPG-CNN-Attention (deterministic heads), readable top to bottom.

Centralised training, decentralised execution: agents share the actor and the critic and get their
one-hot id (and, with `position_inputs`, every UAV's coordinates); the critic Q_i(s, a_1..a_M) sees the
global state and the joint action. Per update, with TD3's stabilisers where enabled:

    ã'  = clip(π'(o') + clip(N(0, σ_tgt²), ±c), ±1)                  target policy smoothing (target_noise)
    y   = r + γ (1 − done) min_j Q'_j(s', ã'_1, …, ã'_M)              twin critics (no bootstrap past the n_T-th slot)
    L_Q = Σ_j (Q_j(s, a) − y)²                                        Eq. (critic_loss), per critic
    every `policy_delay` updates, once `actor_starts` transitions are stored:
    L_π = −Q_1(s, a_1, …, π(o_i), …, a_M) + λ·mean(relu(|u| − u_0)²)  Eq. (actor_loss) + a penalty on the excess
          of the pre-tanh actions u over u_0 (pretanh_free)
          (MADP with η > 0: −Q_1/mean|Q_1| + η·L_diffusion(o_i, a_i), Eq. diffusion_loss on replayed actions)
    θ' ← τ θ + (1 − τ) θ'                                             soft target updates
    gradients clipped to `max_grad_norm` (their norms before clipping are logged)

The reward the agents learn from is `reward_scale` × (E_t^Static − E_t) with reward_baseline "static" (the
error Static UAVs would have in that slot, minus ours: the same optimum as −E_t without the part no action
changes), or × (30 − E_t), the environment's, with "none". The first `learning_starts` transitions use
uniform random actions; exploration noise then decays linearly over `explore_fraction` of the episodes, the
learning rate linearly to 0 from `lr_decay_from` (the paper: 500 and 1300 of 2000 episodes). Logs are
namespaced like CleanRL's (`charts/episodic_return`, `losses/qf_loss`, `diagnostics/saturated_share`).

This module holds the config (MADDPGConfig) and the agent (MADDPG: act, critic target, update); the
replay buffer is `replay.py`, the training loop, its checkpoints and the planner adapter `trainer.py`.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from laeutils.core.settings import PlannerLearning, nonneg, one_of, section, setting
from laeutils.planning.networks import ACTOR_HEADS, ENCODERS, Actor, Critic


@section
class MADDPGConfig(PlannerLearning):
    """One planner's hyperparameters: the `planner_training` keys that decide its training (`PlannerLearning`, their
    types, rules and meanings in laeutils.core.settings and docs/parameters.md) and the planner's variant and seed. Built
    from the parameters by `laeutils.planning.runs.config_for`, or with `of(params["planner_training"], ...)`."""

    encoder: str = setting(one_of(tuple(ENCODERS)), f"one of {list(ENCODERS)}", "–", "paper",
                           '"attention" (MADP, CNN-Attention) or "cnn" (the latest slot only: MADDPG-CNN)')
    actor_head: str = setting(one_of(ACTOR_HEADS), f"one of {list(ACTOR_HEADS)}", "–", "paper",
                              '"diffusion" (MADP: a DDPM over the move) or "deterministic" (the MADDPG baselines)')
    seed: int = setting(nonneg, "an integer >= 0", "–", "ours",
                        "seed of the networks, the episode draw, the exploration and the buffer sampling")


class MADDPG:
    """Shared actor and critic(s) (with target copies) for M agents; `act` for rollouts, `update` for learning."""

    def __init__(self, cfg: MADDPGConfig, obs_shape, state_shape, n_agents: int, action_dim: int = 2):
        """obs_shape [K, C, h, w]: one agent's pooled observation; state_shape [K, C_s, h, w]: the pooled state."""
        torch.manual_seed(cfg.seed)
        self.cfg, self.m, self.action_dim = cfg, n_agents, action_dim
        k, c = obs_shape[0], obs_shape[1]
        coord_dim = 2 * n_agents if cfg.position_inputs else 0
        enc = ENCODERS[cfg.encoder](c, cfg.width, cfg.dim, k)
        self.actor = Actor(enc, n_agents, action_dim, cfg.actor_head, cfg.hidden, cfg.diffusion_steps, coord_dim)
        self.critics = nn.ModuleList(Critic(state_shape[1], k, n_agents, action_dim, cfg.width, cfg.dim, cfg.hidden,
                                            coord_dim) for _ in range(2 if cfg.twin_critics else 1))
        self.actor_t, self.critics_t = copy.deepcopy(self.actor), copy.deepcopy(self.critics)
        for p in (*self.actor_t.parameters(), *self.critics_t.parameters()):
            p.requires_grad_(False)
        self.opt_actor = torch.optim.AdamW(self.actor.parameters(), lr=cfg.lr_actor, weight_decay=0.0)
        self.opt_critic = torch.optim.AdamW(self.critics.parameters(), lr=cfg.lr_critic, weight_decay=0.0)
        self.ids = torch.eye(n_agents)
        self.updates = 0

    @property
    def critic(self) -> Critic:
        """The first critic (the one the actor follows)."""
        return self.critics[0]

    def coords(self, c: torch.Tensor | None, b: int) -> torch.Tensor | None:
        """[B, M, 2] coordinates -> [B·M, 2M], every UAV's for each agent's row (None without position inputs)."""
        if not self.cfg.position_inputs:
            return None
        if c is None:
            raise ValueError("this agent takes the UAVs' coordinates (position_inputs=True): pass them (coords_of(env))")
        return c.reshape(b, -1).repeat_interleave(self.m, dim=0)

    def pretanh(self, actor, o: torch.Tensor, c: torch.Tensor | None, differentiable: bool,
                generator=None) -> torch.Tensor:
        """o [B, M, K, C, h, w] -> pre-tanh actions [B, M, A], every agent through the shared `actor`."""
        b = o.shape[0]
        ids = self.ids.repeat(b, 1)
        return actor.pretanh(o.flatten(0, 1), ids, self.coords(c, b), differentiable=differentiable,
                             generator=generator).reshape(b, self.m, -1)

    def q_each(self, critic, s, joints, c=None) -> torch.Tensor:
        """Q_i(s, joints[:, i]) for every agent i, in one critic call: joints [B, M, M, A] -> [B, M]."""
        b = s.shape[0]
        return critic(s.repeat_interleave(self.m, dim=0), joints.flatten(0, 1), self.ids.repeat(b, 1),
                      self.coords(c, b)).reshape(b, self.m)

    def q_all(self, critic, s, joint, c=None) -> torch.Tensor:
        """Q_i(s, joint) for every agent i, the same joint action [B, M, A] for all: [B, M]."""
        return self.q_each(critic, s, joint[:, None].expand(-1, self.m, -1, -1), c)

    def policy(self, o: np.ndarray, rng: np.random.Generator, c: np.ndarray | None = None):
        """Pooled observations [n, M, K, C, h, w] (and coordinates [n, M, 2]) -> (noiseless actions, pre-tanh)
        [n, M, A]."""
        gen = torch.Generator().manual_seed(int(rng.integers(2**31 - 1)))
        with torch.no_grad():
            pre = self.pretanh(self.actor, torch.from_numpy(o), None if c is None else torch.from_numpy(c),
                               differentiable=False, generator=gen)
        return torch.tanh(pre).numpy(), pre.numpy()

    def act(self, o: np.ndarray, sigma: float, rng: np.random.Generator, c: np.ndarray | None = None) -> np.ndarray:
        """Actions [n, M, A]: the policy's with N(0, σ²) exploration, clipped to [−1, 1]."""
        a, _ = self.policy(o, rng, c)
        if sigma > 0:
            a = a + rng.normal(0.0, sigma, a.shape)
        return np.clip(a, -1.0, 1.0)

    def bc_batch(self, batch: dict):
        """What the denoising term of the actor loss clones: (o [B, M, K, C, h, w], c [B, M, 2] or None, actions
        [B, M, A]). Here the replayed batch, as Diffusion-QL; a subclass may clone a teacher's moves instead
        (studies/teacher_distillation)."""
        return batch["o"], batch.get("c"), batch["a"]

    def critic_target(self, batch: dict) -> torch.Tensor:
        """y = r + γ (1 − done) min_j Q'_j(s', ã'), [B, M]; done = the n_T-th slot (no bootstrap)."""
        cfg = self.cfg
        with torch.no_grad():
            a2 = torch.tanh(self.pretanh(self.actor_t, batch["o2"], batch.get("c2"), differentiable=False))
            if cfg.target_noise > 0:
                noise = (torch.randn_like(a2) * cfg.target_noise).clamp(-cfg.target_noise_clip, cfg.target_noise_clip)
                a2 = (a2 + noise).clamp(-1.0, 1.0)
            q2 = torch.stack([self.q_all(q, batch["s2"], a2, batch.get("c2"))
                              for q in self.critics_t]).min(dim=0).values
            return batch["r"][:, None] + cfg.gamma * (1 - batch["d"])[:, None] * q2

    def _step(self, opt, params, loss) -> float:
        """Backward, clip to max_grad_norm, step; -> the gradient norm before clipping."""
        opt.zero_grad(set_to_none=True)
        loss.backward()
        norm = torch.nn.utils.clip_grad_norm_(params, self.cfg.max_grad_norm if self.cfg.max_grad_norm > 0 else math.inf)
        opt.step()
        return float(norm)

    def update(self, batch: dict, lr_factor: float = 1.0, actor: bool = True) -> dict:
        """One critic update, and (every `policy_delay` updates, when `actor`) one actor and target update."""
        cfg = self.cfg
        for opt, lr in ((self.opt_actor, cfg.lr_actor), (self.opt_critic, cfg.lr_critic)):
            for g in opt.param_groups:
                g["lr"] = lr * lr_factor
        y = self.critic_target(batch)
        qs = [self.q_all(q, batch["s"], batch["a"], batch.get("c")) for q in self.critics]
        losses = [F.mse_loss(q, y) for q in qs]
        critic_norm = self._step(self.opt_critic, self.critics.parameters(), sum(losses))
        self.updates += 1
        out = {"losses/qf_loss": losses[0].item(), "losses/td_rms": float(np.sqrt(losses[0].item())),
               "losses/qf_values": qs[0].mean().item(), "losses/critic_grad_norm": critic_norm}
        if not actor or self.updates % cfg.policy_delay:
            return out
        pre = self.pretanh(self.actor, batch["o"], batch.get("c"), differentiable=True)  # all T steps
        new = torch.tanh(pre)
        own = self.ids.bool()[None, :, :, None]  # joints[:, i]: agent i's action from the actor, the others' from the buffer
        joints = torch.where(own, new[:, None], batch["a"][:, None])
        q_pi = self.q_each(self.critic, batch["s"], joints, batch.get("c"))
        actor_loss = -q_pi.mean()
        if cfg.actor_head == "diffusion" and cfg.bc_weight > 0:  # Diffusion-QL: −Q/|Q| + η L_d on cloned actions
            o_bc, c_bc, a_bc = self.bc_batch(batch)
            feats = self.actor.features(o_bc.flatten(0, 1), self.ids.repeat(len(o_bc), 1), self.coords(c_bc, len(o_bc)))
            bc = self.actor.head.loss(feats, a_bc.flatten(0, 1))
            actor_loss = -q_pi.mean() / q_pi.abs().mean().detach().clamp_min(1e-6) + cfg.bc_weight * bc
            out["losses/bc_loss"] = bc.item()
        if cfg.pretanh_penalty > 0:
            actor_loss = actor_loss + cfg.pretanh_penalty * pretanh_excess(pre, cfg.pretanh_free)
        out["losses/actor_grad_norm"] = self._step(self.opt_actor, self.actor.parameters(), actor_loss)
        out["losses/actor_loss"] = actor_loss.item()
        with torch.no_grad():
            for net, tgt in ((self.actor, self.actor_t), (self.critics, self.critics_t)):
                for p, pt in zip(net.parameters(), tgt.parameters()):
                    pt.lerp_(p, cfg.tau)
        return out


def pretanh_excess(pre: torch.Tensor, free: float) -> torch.Tensor:
    """mean(relu(|pre| − free)²): the pre-tanh actions' squared excess over `free` (free 0: mean(pre²), exactly)."""
    return (F.relu(pre.abs() - free) ** 2).mean()


def schedules(cfg: MADDPGConfig, episode: int) -> tuple[float, float]:
    """(exploration σ, learning-rate factor) at a training episode (0-based)."""
    frac = episode / cfg.episodes
    sigma = cfg.explore_sigma + (cfg.explore_sigma_min - cfg.explore_sigma) * min(1.0, frac / cfg.explore_fraction)
    lr = 1.0 if frac < cfg.lr_decay_from else max(0.0, (1 - frac) / (1 - cfg.lr_decay_from))
    return sigma, lr
