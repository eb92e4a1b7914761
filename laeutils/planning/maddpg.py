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
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from laeutils.params import SCHEMA, ParamError, check_values
from laeutils.planning.networks import ACTOR_HEADS, ENCODERS, Actor, Critic, pool
from laeutils.planning.planners import Planner
from laeutils.paths import rel
from laeutils.progress import bar
from laeutils.reconstruction.training import DIGEST_KEY, CheckpointError, save_checkpoint, state_digest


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
    buffer_size: int = 10000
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
        """The parameter files' rules (laeutils.params.SCHEMA["planner_training"]) for every field they cover."""
        if self.encoder not in ENCODERS:
            raise ParamError(f"parameter 'MADDPGConfig.encoder' = {self.encoder!r} is not allowed: expected one of "
                             f"{list(ENCODERS)}")
        if self.actor_head not in ACTOR_HEADS:
            raise ParamError(f"parameter 'MADDPGConfig.actor_head' = {self.actor_head!r} is not allowed: expected one "
                             f"of {list(ACTOR_HEADS)}")
        ruled = SCHEMA["planner_training"]
        check_values("planner_training", {k: v for k, v in asdict(self).items() if k in ruled})
        if self.seed < 0 or isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ParamError(f"parameter 'MADDPGConfig.seed' = {self.seed!r} is not allowed: expected an integer >= 0")


class ReplayBuffer:
    """Transitions (o, s, a, r, o', s', done) of all agents, pooled, in preallocated arrays, stored compactly.

    The agents' observations [M, K, 5, h, w] share their channels 0, 1, 4 (reconstruction, sensed cells,
    clock) with each other and with the state; only the position channels differ, and those are small
    integers (max-pooled counts). So a transition keeps the shared channels once (float32 [K, 3, h, w]),
    the agents' position channels (uint8 [M, K, 2, h, w]) and the state's (uint8 [K, h, w]): 43 kB instead
    of 197 kB per transition at M = 4, K = 4, 16 × 16 cells, rebuilt exactly by `sample` (tests/test_madp.py)."""

    SHARED = (0, 1, 4)  # observation channels common to all agents: reconstruction, sensed, clock

    def __init__(self, capacity: int, obs_shape, state_shape, n_agents: int, action_dim: int):
        k, c, h, w = obs_shape
        if c != 5 or tuple(state_shape) != (k, 4, h, w):
            raise ValueError(f"ReplayBuffer expects observations [K, 5, h, w] and state [K, 4, h, w], got "
                             f"{tuple(obs_shape)} and {tuple(state_shape)}")
        self.capacity, self.size, self.next, self.m = capacity, 0, 0, n_agents
        self.arrays = {}
        for tag in ("", "2"):
            self.arrays["shared" + tag] = np.zeros((capacity, k, 3, h, w), np.float32)
            self.arrays["opos" + tag] = np.zeros((capacity, n_agents, k, 2, h, w), np.uint8)
            self.arrays["spos" + tag] = np.zeros((capacity, k, h, w), np.uint8)
        self.arrays["a"] = np.zeros((capacity, n_agents, action_dim), np.float32)
        self.arrays["r"] = np.zeros(capacity, np.float32)
        self.arrays["d"] = np.zeros(capacity, np.float32)

    @staticmethod
    def _counts(x: np.ndarray, what: str) -> np.ndarray:
        q = np.rint(x)
        if np.abs(q - x).max(initial=0) > 0 or q.min(initial=0) < 0 or q.max(initial=0) > 255:
            raise ValueError(f"{what} must hold small non-negative integers (max-pooled position counts)")
        return q.astype(np.uint8)

    def _split(self, o: np.ndarray, s: np.ndarray):
        return (o[:, 0][:, :, self.SHARED], self._counts(o[:, :, :, 2:4], "observation channels 2-3"),
                self._counts(s[:, :, 2], "state channel 2"))

    def add(self, o, s, a, r, o2, s2, done) -> None:
        """Add a batch of n transitions (leading axis n), overwriting the oldest when full."""
        n = len(r)
        j = (self.next + np.arange(n)) % self.capacity
        for tag, (oo, ss) in (("", (o, s)), ("2", (o2, s2))):
            shared, opos, spos = self._split(np.asarray(oo, np.float32), np.asarray(ss, np.float32))
            self.arrays["shared" + tag][j], self.arrays["opos" + tag][j], self.arrays["spos" + tag][j] = shared, opos, spos
        self.arrays["a"][j], self.arrays["r"][j], self.arrays["d"][j] = a, r, done
        self.next, self.size = (self.next + n) % self.capacity, min(self.size + n, self.capacity)

    def _rebuild(self, idx: np.ndarray, tag: str) -> tuple[np.ndarray, np.ndarray]:
        shared, opos = self.arrays["shared" + tag][idx], self.arrays["opos" + tag][idx].astype(np.float32)
        b, k, _, h, w = shared.shape
        common = np.broadcast_to(shared[:, None], (b, self.m, k, 3, h, w))
        o = np.concatenate([common[:, :, :, :2], opos, common[:, :, :, 2:]], axis=3)
        spos = self.arrays["spos" + tag][idx].astype(np.float32)[:, :, None]
        s = np.concatenate([shared[:, :, :2], spos, shared[:, :, 2:]], axis=2)
        return o, s

    def sample(self, rng: np.random.Generator, n: int) -> dict[str, torch.Tensor]:
        idx = rng.integers(0, self.size, n)
        (o, s), (o2, s2) = self._rebuild(idx, ""), self._rebuild(idx, "2")
        out = {"o": o, "s": s, "o2": o2, "s2": s2, **{k: self.arrays[k][idx] for k in ("a", "r", "d")}}
        return {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in out.items()}

    def state_dict(self) -> dict:
        return {"size": self.size, "next": self.next,
                "arrays": {k: torch.from_numpy(v[: self.size].copy()) for k, v in self.arrays.items()}}

    def load_state_dict(self, state: dict) -> None:
        self.size, self.next = int(state["size"]), int(state["next"])
        for k, v in state["arrays"].items():
            if k not in self.arrays or tuple(v.shape[1:]) != self.arrays[k].shape[1:] or len(v) > self.capacity:
                raise ValueError(f"replay buffer array {k!r} of shape {tuple(v.shape)} does not fit this buffer")
            self.arrays[k][: len(v)] = v.numpy()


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


class Trainer:
    """One resumable training run on `env` (CartographyVecEnv-like: reset(episodes), step(actions),
    observations(), state(), done, cumulative_mse()) with episodes drawn from `episodes_pool` (the
    training split's indices).

    An iteration draws `n_envs` episodes, steps them to their n_T-th slot (one update per step once the
    buffer holds `learning_starts` transitions) and logs a row. Every random draw comes from the run's
    numpy generator and torch's global generator, and both are in `state_dict`, so a run interrupted and
    resumed from a checkpoint (written between iterations) is bit-identical to an uninterrupted one.
    meta: plain values the run depends on beyond `cfg` (the reward checkpoint's digest); a checkpoint with
    other meta is not resumed."""

    def __init__(self, env, episodes_pool, cfg: MADDPGConfig, meta: dict | None = None):
        self.env, self.cfg, self.meta = env, cfg, dict(meta or {})
        self.pool_ids = np.asarray(episodes_pool)
        if self.pool_ids.ndim != 1 or len(self.pool_ids) == 0:
            raise ValueError(f"episodes_pool must be a non-empty 1-D list of training episodes, got {self.pool_ids.tolist()}")
        self.rng = np.random.default_rng(cfg.seed)
        obs = pool(env.reset(self.pool_ids[:1]), cfg.pool)  # a probe for the shapes (draws nothing)
        state = pool(env.state(), cfg.pool)
        self.obs_shape, self.state_shape, self.n_agents = obs.shape[2:], state.shape[1:], obs.shape[1]
        self.agent = MADDPG(cfg, self.obs_shape, self.state_shape, self.n_agents)
        self.buffer = ReplayBuffer(cfg.buffer_size, self.obs_shape, self.state_shape, self.n_agents, 2)
        self.log: list[dict] = []
        self.iteration, self.episodes_done, self.train_s = 0, 0, 0.0
        self.iterations = -(-cfg.episodes // cfg.n_envs)

    @property
    def finished(self) -> bool:
        return self.iteration >= self.iterations

    def run_iteration(self) -> dict:
        """Train on one batch of n_envs episodes; -> its log row (CleanRL-style keys)."""
        cfg, env, t0 = self.cfg, self.env, time.perf_counter()
        obs = pool(env.reset(self.rng.choice(self.pool_ids, cfg.n_envs)), cfg.pool)
        state = pool(env.state(), cfg.pool)  # the state's channels 2 (positions) and 3 (clock) pool as the observations' do
        sigma, lr = schedules(cfg, self.episodes_done)
        ret, losses, steps = np.zeros(cfg.n_envs), [], 0
        while not env.done:
            a = self.agent.act(obs, sigma, self.rng)
            obs2, r, done = env.step(a)
            obs2, state2 = pool(obs2, cfg.pool), pool(env.state(), cfg.pool)
            self.buffer.add(obs, state, a, cfg.reward_scale * r, obs2, state2, np.full(len(r), done))
            ret, obs, state, steps = ret + r, obs2, state2, steps + 1
            if self.buffer.size >= max(cfg.learning_starts, 1):
                for _ in range(cfg.updates_per_step):
                    losses.append(self.agent.update(self.buffer.sample(self.rng, cfg.batch_size), lr))
        self.iteration += 1
        self.episodes_done += cfg.n_envs
        dt = time.perf_counter() - t0
        self.train_s += dt
        row = {"iteration": self.iteration, "episodes": self.episodes_done, "charts/episodic_return": float(ret.mean()),
               "charts/cumulative_mse_db2": float(env.cumulative_mse().mean()), "charts/explore_sigma": sigma,
               "charts/lr_factor": lr, "charts/slot_steps_per_s": steps * cfg.n_envs / dt,
               "charts/updates_per_s": len(losses) / dt}
        for k in losses[0] if losses else ():
            row[k] = float(np.mean([x[k] for x in losses]))
        self.log.append(row)
        return row

    def train(self, checkpoint: Path | None = None, checkpoint_every: int = 25, progress: bool = True,
              desc: str = "MADDPG", stop_after: int | None = None, on_mismatch: str = "raise") -> "Trainer":
        """Run the remaining iterations (resuming from `checkpoint` if it exists), writing `checkpoint`
        every `checkpoint_every` iterations and at the end. stop_after: stop after that many iterations
        of this call (to test an interruption). A checkpoint with other `meta` raises CheckpointError
        (on_mismatch="raise") or is ignored, training from scratch ("restart")."""
        if on_mismatch not in ("raise", "restart"):
            raise ValueError(f"on_mismatch={on_mismatch!r} must be 'raise' or 'restart'")
        if checkpoint is not None and Path(checkpoint).is_file():
            state = load_run_checkpoint(checkpoint)
            if state.get("meta", {}) != self.meta and on_mismatch == "restart":
                print(f"{rel(Path(checkpoint))} was written against another reward or meta: training from scratch")
            else:
                self.load_state_dict(state)
        resumed_s = self.train_s
        todo = range(self.iteration, self.iterations)
        if stop_after is not None:
            todo = todo[:stop_after]
        for _ in bar(todo, desc=f"{desc}: training iterations ({self.cfg.n_envs} episodes each)", disable=not progress,
                     initial=self.iteration, total=self.iterations):
            self.run_iteration()
            if checkpoint is not None and (self.iteration % checkpoint_every == 0 or self.finished):
                save_checkpoint(Path(checkpoint), self.state_dict())
        self.train_s_this_call = self.train_s - resumed_s
        return self

    def state_dict(self) -> dict:
        a = self.agent
        return {"kind": "maddpg-trainer", "config": asdict(self.cfg), "meta": self.meta, "iteration": self.iteration,
                "episodes_done": self.episodes_done, "train_s": self.train_s, "log": self.log,
                "nets": {k: getattr(a, k).state_dict() for k in ("actor", "critic", "actor_t", "critic_t")},
                "opts": {"actor": a.opt_actor.state_dict(), "critic": a.opt_critic.state_dict()},
                "rng": {"numpy": self.rng.bit_generator.state, "torch": torch.get_rng_state()},
                "buffer": self.buffer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        if state["config"] != asdict(self.cfg):
            diff = {k: (v, asdict(self.cfg).get(k)) for k, v in state["config"].items() if asdict(self.cfg).get(k) != v}
            raise CheckpointError(f"the resume checkpoint was written with other settings (saved, now): {diff}; "
                                  "delete it to train from scratch")
        if state.get("meta", {}) != self.meta:
            raise CheckpointError(f"the resume checkpoint was written with other meta (saved {state.get('meta', {})}, "
                                  f"now {self.meta}); delete it to train from scratch")
        a = self.agent
        for k, sd in state["nets"].items():
            getattr(a, k).load_state_dict(sd)
        a.opt_actor.load_state_dict(state["opts"]["actor"])
        a.opt_critic.load_state_dict(state["opts"]["critic"])
        self.rng.bit_generator.state = state["rng"]["numpy"]
        torch.set_rng_state(state["rng"]["torch"])
        self.buffer.load_state_dict(state["buffer"])
        self.iteration, self.episodes_done = int(state["iteration"]), int(state["episodes_done"])
        self.train_s, self.log = float(state["train_s"]), list(state["log"])


def load_verified(path: Path, kind: str, what: str) -> dict:
    """A checkpoint of this module's `kind` ("maddpg-trainer", "maddpg-policy"), its sha256 checked (as the
    reconstructors' checkpoints). what: the words for errors ("checkpoint", "policy")."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{what} {rel(path)} does not exist: run its training stage (dvc repro train_planner)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # unpickling errors come in many types
        raise CheckpointError(f"{rel(path)} is not a readable {what} (corrupt?): {type(e).__name__}: {e}; "
                              "delete it and rerun") from e
    if not isinstance(state, dict) or state.get("kind") != kind:
        raise CheckpointError(f"{rel(path)} is not a planner {what} ({kind})")
    if state.get(DIGEST_KEY) != state_digest(state):
        raise CheckpointError(f"{rel(path)} is corrupt: its contents do not match the stored sha256; delete it and rerun")
    return state


def load_run_checkpoint(path: Path) -> dict:
    """A verified Trainer checkpoint."""
    return load_verified(path, "maddpg-trainer", "checkpoint")


def train(env, episodes_pool, cfg: MADDPGConfig, progress: bool = True, desc: str = "MADDPG") -> tuple[MADDPG, list[dict]]:
    """Train from scratch without checkpoints. -> (agent, per-iteration log)."""
    t = Trainer(env, episodes_pool, cfg).train(progress=progress, desc=desc)
    return t.agent, t.log


class LearnedPlanner(Planner):
    """A trained actor behind the `Planner` API (decentralised execution, no exploration noise)."""

    def __init__(self, agent: MADDPG, name: str, slug: str):
        self.agent, self.name, self.slug = agent, name, slug

    def act(self, env, obs, rng):
        return self.agent.act(pool(obs, self.agent.cfg.pool), 0.0, rng)
