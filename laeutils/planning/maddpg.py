"""MADDPG with a pluggable actor (Section IV-B): MADP (temporal-attention encoder + DDPM head) and the
paper's baselines MADDPG-CNN and MADDPG-CNN-Attention (deterministic heads), readable top to bottom.

Centralised training, decentralised execution: agents share the actor and the critic and get their
one-hot id; the critic Q_i(s, a_1..a_M) sees the global state and the joint action. Per update:

    y   = r + γ (1 − done) Q'_i(s', π'(o'_1), …, π'(o'_M))          (no bootstrap past the n_T-th slot)
    L_Q = (Q_i(s, a) − y)²                                           Eq. (critic_loss)
    L_π = −Q_i(s, a_1, …, π(o_i), …, a_M) [+ η·L_diffusion(o_i, a_i)]  Eq. (actor_loss) [+ Diffusion-QL's BC term]
    θ' ← τ θ + (1 − τ) θ'                                            soft target updates

The reward is the environment's 30 − E_t times `reward_scale`. Exploration noise decays linearly over
the first `explore_fraction` of the episodes, the learning rate linearly to 0 from `lr_decay_from`
(the paper: 500 and 1300 of 2000 episodes). Logs are namespaced like CleanRL's
(`charts/episodic_return`, `losses/qf_loss`, `losses/actor_loss`).
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from laeutils.planning.networks import ENCODERS, Actor, Critic, pool
from laeutils.planning.planners import Planner
from laeutils.progress import bar


@dataclass(frozen=True)
class MADDPGConfig:
    """Hyperparameters; values the paper does not state are ours (docs/parameters.md)."""

    encoder: str = "attention"
    """state encoder: "attention" (MADP, CNN-Attention) or "cnn" (the latest slot only: MADDPG-CNN)"""
    actor_head: str = "diffusion"
    """"diffusion" (MADP: a DDPM over the move) or "deterministic" (the MADDPG baselines)"""
    diffusion_steps: int = 6
    """T, denoising steps (the paper: 6)"""
    bc_weight: float = 0.0
    """η of Diffusion-QL's behaviour-cloning term; 0 = the paper's actor loss, −Q only"""
    episodes: int = 2000
    """training episodes (the paper: 2000)"""
    n_envs: int = 8
    """episodes stepped together (one batched reconstruction per slot)"""
    gamma: float = 0.95
    """discount γ"""
    tau: float = 0.01
    """soft target update rate τ"""
    lr_actor: float = 3e-4
    """actor learning rate (AdamW), decayed linearly to 0 from `lr_decay_from`"""
    lr_critic: float = 1e-3
    """critic learning rate"""
    lr_decay_from: float = 0.65
    """fraction of the episodes after which the learning rates decay linearly to 0 (the paper: 1300 / 2000)"""
    explore_sigma: float = 0.3
    """initial std of the Gaussian exploration noise on actions in [−1, 1]"""
    explore_fraction: float = 0.25
    """fraction of the episodes over which the exploration noise decays linearly to `explore_sigma_min`"""
    explore_sigma_min: float = 0.02
    """exploration std after the decay"""
    batch_size: int = 64
    """transitions per update"""
    buffer_size: int = 20000
    """replay buffer capacity (transitions; each holds all agents)"""
    updates_per_step: int = 1
    """gradient updates per environment step (of n_envs transitions)"""
    learning_starts: int = 256
    """transitions collected before the first update"""
    reward_scale: float = 0.1
    """rewards are multiplied by this for learning (30 − E_t is tens of dB²)"""
    pool: int = 4
    """observations are average-pooled by this factor (64 × 64 -> 16 × 16 cells), positions max-pooled"""
    width: int = 16
    """channels of the first conv layer"""
    dim: int = 64
    """state feature width D"""
    hidden: int = 128
    """MLP width of the heads and the critic"""
    seed: int = 0
    """seed of the networks, the episode draw, the exploration and the buffer sampling"""

    def __post_init__(self):
        for k in ("episodes", "n_envs", "batch_size", "buffer_size", "diffusion_steps", "pool", "width", "dim", "hidden"):
            if getattr(self, k) < 1:
                raise ValueError(f"MADDPGConfig.{k}={getattr(self, k)!r} must be >= 1")
        if self.encoder not in ENCODERS:
            raise ValueError(f"MADDPGConfig.encoder={self.encoder!r} must be one of {list(ENCODERS)}")
        if not 0 < self.gamma <= 1 or not 0 < self.tau <= 1:
            raise ValueError(f"gamma={self.gamma}, tau={self.tau} must lie in (0, 1]")


class ReplayBuffer:
    """Transitions (o, s, a, r, o', s', done) of all agents, pooled, in preallocated float arrays."""

    def __init__(self, capacity: int, obs_shape, state_shape, n_agents: int, action_dim: int):
        self.capacity, self.size, self.next = capacity, 0, 0
        f = np.float32
        self.o = np.zeros((capacity, n_agents, *obs_shape), f)
        self.o2 = np.zeros_like(self.o)
        self.s = np.zeros((capacity, *state_shape), f)
        self.s2 = np.zeros_like(self.s)
        self.a = np.zeros((capacity, n_agents, action_dim), f)
        self.r = np.zeros(capacity, f)
        self.d = np.zeros(capacity, f)

    def add(self, o, s, a, r, o2, s2, done) -> None:
        """Add a batch of n transitions (leading axis n), overwriting the oldest when full."""
        n = len(r)
        j = (self.next + np.arange(n)) % self.capacity
        self.o[j], self.s[j], self.a[j], self.r[j] = o, s, a, r
        self.o2[j], self.s2[j], self.d[j] = o2, s2, done
        self.next, self.size = (self.next + n) % self.capacity, min(self.size + n, self.capacity)

    def sample(self, rng: np.random.Generator, n: int) -> dict[str, torch.Tensor]:
        idx = rng.integers(0, self.size, n)
        return {k: torch.from_numpy(getattr(self, k)[idx]) for k in ("o", "s", "a", "r", "o2", "s2", "d")}


class MADDPG:
    """Shared actor and critic (with target copies) for M agents; `act` for rollouts, `update` for learning."""

    def __init__(self, cfg: MADDPGConfig, obs_shape, state_shape, n_agents: int, action_dim: int = 2):
        torch.manual_seed(cfg.seed)
        self.cfg, self.m, self.action_dim = cfg, n_agents, action_dim
        k, c = obs_shape[0], obs_shape[1]
        enc = ENCODERS[cfg.encoder](c, cfg.width, cfg.dim, k)
        self.actor = Actor(enc, n_agents, action_dim, cfg.actor_head, cfg.hidden, cfg.diffusion_steps)
        self.critic = Critic(state_shape[1], k, n_agents, action_dim, cfg.width, cfg.dim, cfg.hidden)
        self.actor_t, self.critic_t = copy.deepcopy(self.actor), copy.deepcopy(self.critic)
        for p in (*self.actor_t.parameters(), *self.critic_t.parameters()):
            p.requires_grad_(False)
        self.opt_actor = torch.optim.AdamW(self.actor.parameters(), lr=cfg.lr_actor, weight_decay=0.0)
        self.opt_critic = torch.optim.AdamW(self.critic.parameters(), lr=cfg.lr_critic, weight_decay=0.0)
        self.ids = torch.eye(n_agents)

    def _actions(self, actor, o: torch.Tensor, differentiable: bool, generator=None) -> torch.Tensor:
        """o [B, M, K, C, h, w] -> [B, M, A], every agent through the shared actor."""
        b = o.shape[0]
        ids = self.ids.repeat(b, 1)
        return actor(o.flatten(0, 1), ids, differentiable=differentiable, generator=generator).reshape(b, self.m, -1)

    def _q_each(self, critic, s, joints) -> torch.Tensor:
        """Q_i(s, joints[:, i]) for every agent i, in one critic call: joints [B, M, M, A] -> [B, M]."""
        b = s.shape[0]
        return critic(s.repeat_interleave(self.m, dim=0), joints.flatten(0, 1), self.ids.repeat(b, 1)).reshape(b, self.m)

    def _q_all(self, critic, s, joint) -> torch.Tensor:
        """Q_i(s, joint) for every agent i, the same joint action [B, M, A] for all: [B, M]."""
        return self._q_each(critic, s, joint[:, None].expand(-1, self.m, -1, -1))

    def act(self, o: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
        """Pooled observations [n, M, K, C, h, w] -> actions [n, M, A] with N(0, σ²) exploration, clipped."""
        gen = torch.Generator().manual_seed(int(rng.integers(2**31 - 1)))
        with torch.no_grad():
            a = self._actions(self.actor, torch.from_numpy(o), differentiable=False, generator=gen).numpy()
        if sigma > 0:
            a = a + rng.normal(0.0, sigma, a.shape)
        return np.clip(a, -1.0, 1.0)

    def critic_target(self, batch: dict) -> torch.Tensor:
        """y = r + γ (1 − done) Q'_i(s', π'(o')), [B, M]; done = the n_T-th slot (no bootstrap)."""
        with torch.no_grad():
            a2 = self._actions(self.actor_t, batch["o2"], differentiable=False)
            q2 = self._q_all(self.critic_t, batch["s2"], a2)
            return batch["r"][:, None] + self.cfg.gamma * (1 - batch["d"])[:, None] * q2

    def update(self, batch: dict, lr_factor: float = 1.0) -> dict:
        for opt, lr in ((self.opt_actor, self.cfg.lr_actor), (self.opt_critic, self.cfg.lr_critic)):
            for g in opt.param_groups:
                g["lr"] = lr * lr_factor
        y = self.critic_target(batch)
        q = self._q_all(self.critic, batch["s"], batch["a"])
        qf_loss = F.mse_loss(q, y)
        self.opt_critic.zero_grad(set_to_none=True)
        qf_loss.backward()
        self.opt_critic.step()

        b = batch["s"].shape[0]
        new = self._actions(self.actor, batch["o"], differentiable=True)  # [B, M, A], graph through all T steps
        own = self.ids.bool()[None, :, :, None]  # joints[:, i]: agent i's action from the actor, the others' from the buffer
        joints = torch.where(own, new[:, None], batch["a"][:, None])
        q_pi = self._q_each(self.critic, batch["s"], joints)
        actor_loss = -q_pi.mean()
        if self.cfg.actor_head == "diffusion" and self.cfg.bc_weight > 0:  # Diffusion-QL: L_d − η Q / |Q|
            bc = self.actor.head.loss(self.actor.features(batch["o"].flatten(0, 1), self.ids.repeat(b, 1)),
                                      batch["a"].flatten(0, 1))
            actor_loss = bc - self.cfg.bc_weight * q_pi.mean() / q_pi.abs().mean().detach().clamp_min(1e-6)
        self.opt_actor.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.opt_actor.step()
        with torch.no_grad():
            for net, tgt in ((self.actor, self.actor_t), (self.critic, self.critic_t)):
                for p, pt in zip(net.parameters(), tgt.parameters()):
                    pt.lerp_(p, self.cfg.tau)
        return {"losses/qf_loss": qf_loss.item(), "losses/actor_loss": actor_loss.item(), "losses/qf_values": q.mean().item()}


def schedules(cfg: MADDPGConfig, episode: int) -> tuple[float, float]:
    """(exploration σ, learning-rate factor) at a training episode (0-based)."""
    frac = episode / cfg.episodes
    sigma = cfg.explore_sigma + (cfg.explore_sigma_min - cfg.explore_sigma) * min(1.0, frac / cfg.explore_fraction)
    lr = 1.0 if frac < cfg.lr_decay_from else max(0.0, (1 - frac) / (1 - cfg.lr_decay_from))
    return sigma, lr


def train(env, episodes_pool, cfg: MADDPGConfig, progress: bool = True, desc: str = "MADDPG") -> tuple[MADDPG, list[dict]]:
    """Train on `env` (CartographyVecEnv-like: reset(episodes), step(actions), observations(), state(), done)
    with episodes drawn from `episodes_pool` (the training split's indices). -> (agent, per-iteration log)."""
    rng = np.random.default_rng(cfg.seed)

    def reset():
        return pool(env.reset(rng.choice(episodes_pool, cfg.n_envs)), cfg.pool), pool(env.state(), cfg.pool)

    obs, state = reset()  # the state's channels 2 (positions) and 3 (clock) pool as the observations' do
    agent = MADDPG(cfg, obs.shape[2:], state.shape[1:], obs.shape[1])
    buf = ReplayBuffer(cfg.buffer_size, obs.shape[2:], state.shape[1:], obs.shape[1], 2)
    log, done_episodes = [], 0
    iterations = -(-cfg.episodes // cfg.n_envs)
    for it in bar(range(iterations), desc=f"{desc}: training iterations ({cfg.n_envs} episodes each)", disable=not progress):
        if it:
            obs, state = reset()
        sigma, lr = schedules(cfg, done_episodes)
        ret, losses = np.zeros(cfg.n_envs), []
        while not env.done:
            a = agent.act(obs, sigma, rng)
            obs2, r, done = env.step(a)
            obs2, state2 = pool(obs2, cfg.pool), pool(env.state(), cfg.pool)
            buf.add(obs, state, a, cfg.reward_scale * r, obs2, state2, np.full(len(r), done))
            ret += r
            obs, state = obs2, state2
            if buf.size >= cfg.learning_starts:
                for _ in range(cfg.updates_per_step):
                    losses.append(agent.update(buf.sample(rng, cfg.batch_size), lr))
        done_episodes += cfg.n_envs
        row = {"iteration": it + 1, "episodes": done_episodes, "charts/episodic_return": float(ret.mean()),
               "charts/cumulative_mse_db2": float(env.cumulative_mse().mean()), "charts/explore_sigma": sigma,
               "charts/lr_factor": lr}
        for k in losses[0] if losses else ():
            row[k] = float(np.mean([x[k] for x in losses]))
        log.append(row)
    return agent, log


class LearnedPlanner(Planner):
    """A trained actor behind the `Planner` API (decentralised execution, no exploration noise)."""

    def __init__(self, agent: MADDPG, name: str, slug: str):
        self.agent, self.name, self.slug = agent, name, slug

    def act(self, env, obs, rng):
        return self.agent.act(pool(obs, self.agent.cfg.pool), 0.0, rng)
