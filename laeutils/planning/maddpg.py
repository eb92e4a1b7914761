"""MADDPG with a pluggable actor (Section IV-B): MADP (temporal-attention encoder + DDPM head) and the
paper's baselines MADDPG-CNN and MADDPG-CNN-Attention (deterministic heads), readable top to bottom.

Centralised training, decentralised execution: agents share the actor and the critic and get their
one-hot id (and, with `position_inputs`, every UAV's coordinates); the critic Q_i(s, a_1..a_M) sees the
global state and the joint action. Per update, with TD3's stabilisers where enabled:

    ã'  = clip(π'(o') + clip(N(0, σ_tgt²), ±c), ±1)                  target policy smoothing (target_noise)
    y   = r + γ (1 − done) min_j Q'_j(s', ã'_1, …, ã'_M)              twin critics (no bootstrap past the n_T-th slot)
    L_Q = Σ_j (Q_j(s, a) − y)²                                        Eq. (critic_loss), per critic
          (+ Σ_j mean_k (Q_j(s, a'_k) − (r'_k + y − r))² with counterfactual_moves K: one UAV's K other moves in
          the same slot, their rewards r'_k measured, the continuation y − r shared; ours)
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
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from laeutils.params import SCHEMA, ParamError, check_planner_training, check_values
from laeutils.paths import rel
from laeutils.planning.diagnostics import discounted_returns, rollout_stats, value_stats, write_csv
from laeutils.planning.glimpse import GlimpseCritic, GlimpseFeatures, glimpse, glimpse_channels
from laeutils.planning.networks import ACTOR_HEADS, ENCODERS, Actor, Critic, pool
from laeutils.planning.planners import Planner
from laeutils.planning.sensors import apply_moves, local_moves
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
    """η of the denoising loss in MADP's actor loss (−Q/mean|Q| + η·L_diffusion, Diffusion-QL's form); 0 = −Q only"""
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
    explore_sigma_min: float = 0.15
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
    twin_critics: bool = True
    """TD3's two critics, the target the smaller of their targets (ours)"""
    policy_delay: int = 2
    """critic updates per actor (and target) update; 1 = every update (TD3: 2)"""
    target_noise: float = 0.2
    """std of the noise on the target actions (TD3's target policy smoothing); 0 = none"""
    target_noise_clip: float = 0.5
    """the target noise is clipped to ± this"""
    actor_starts: int = 1024
    """transitions stored before the actor updates (the critic alone learns before: warm-up)"""
    max_grad_norm: float = 1.0
    """gradients of the actor and the critics clipped to this norm; 0 = no clipping"""
    pretanh_penalty: float = 0.1
    """λ of the penalty λ·mean(relu(|pretanh| − pretanh_free)²) on the actor's actions before their tanh (keeps
    them off the tanh's flat ends, where the actor's gradient vanishes)"""
    pretanh_free: float = 1.0986
    """|pretanh| up to this is free of the penalty; 0 = λ·mean(pretanh²). atanh(0.8) ≈ 1.0986 leaves every
    move reachable (rint(0.8 · max_move) = max_move for max_move ≥ 2) and penalises only the saturating excess"""
    reward_baseline: str = "static"
    """"static": learn from E_t^Static − E_t (the error Static UAVs would have minus ours); "none": 30 − E_t"""
    position_inputs: bool = True
    """every UAV's (row, col) / grid size, in agent order, as an input of the actors and the critics"""
    reward_normalise: bool = True
    """divide the learning rewards by their std over the uniform random warm-up (fixed from then on: the optimum
    is unchanged, the critic sees unit-scale rewards whatever the reward reconstructor)"""
    critic: str = "mlp"
    """"mlp": networks.Critic (the pooled state, the joint action, the id, the coordinates); "glimpse": the same
    inputs plus a window of the full-resolution state at UAV i's post-move cell (laeutils/planning/glimpse.py;
    ours, issue 24: fitted to counterfactual labels, the MLP critic ranks a UAV's held-out moves at 0.23, a glimpse
    scorer at 0.36; as MADP's TD-trained critic the glimpse did not help: results/benchmarks/move_ceiling.md,
    planner_recipe_stage1.json)"""
    glimpse_radius: int = 6
    """the glimpse critic's window is (2r + 1)² cells around the post-move cell (6: 13 × 13 cells, 52 m)"""
    actor_glimpse: bool = False
    """the actor also sees a full-resolution window of (2(r + max_move) + 1)² cells around its UAV (r =
    glimpse_radius), which holds every post-move cell's window: the paper's local observation o_t^i (ours)"""
    counterfactual_moves: int = 0
    """K: in every step, one UAV drawn per episode also tries K other moves (drawn without replacement from its
    (2·max_move + 1)² moves) in the same slot, the other UAVs at their executed moves, and the critics also fit
    Q_j(s, a'_k) to r'_k + γ (1 − done) min_j Q'_j(s', ã'): the executed transition's continuation, so that
    Q(s, a') − Q(s, a) is fitted to the immediate reward difference r' − r, which no move's TD error isolates
    (ours, issue 24: a UAV's moves are ranked at 0.12–0.22 by the TD-trained critics, at 0.23 by the same
    critic fitted to such labels). Costs K more reconstructions per episode and step; 0 = none"""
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
        if self.critic == "glimpse" and not self.position_inputs:
            raise ParamError("parameter 'MADDPGConfig.critic' = 'glimpse' is not allowed with position_inputs=False: "
                             "the glimpse is read at each UAV's coordinates")
        if self.actor_glimpse and not self.position_inputs:
            raise ParamError("parameter 'MADDPGConfig.actor_glimpse' = True is not allowed with position_inputs=False: "
                             "the window is read at each UAV's coordinates")
        ruled = SCHEMA["planner_training"]
        values = {k: v for k, v in asdict(self).items() if k in ruled}
        check_values("planner_training", values)  # each key's rule, then the cross-key ones: one copy of each
        check_planner_training(values)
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

    def __init__(self, capacity: int, obs_shape, state_shape, n_agents: int, action_dim: int, full_shape=None,
                 counterfactuals: int = 0):
        """full_shape: [C_f, H, W] of the full-resolution glimpse channels stored beside each state (float16), or
        None (the MLP critic needs none). counterfactuals: K joint actions tried beside the executed one, and their
        rewards, stored per transition (`counterfactual_moves`; 0 = none)."""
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
            self.arrays["c" + tag] = np.zeros((capacity, n_agents, 2), np.float32)  # UAV coordinates / grid size
            if full_shape is not None:
                self.arrays["f" + tag] = np.zeros((capacity, *full_shape), np.float16)
        self.arrays["a"] = np.zeros((capacity, n_agents, action_dim), np.float32)
        self.arrays["r"] = np.zeros(capacity, np.float32)
        if counterfactuals:
            self.arrays["a_cf"] = np.zeros((capacity, counterfactuals, n_agents, action_dim), np.float32)
            self.arrays["r_cf"] = np.zeros((capacity, counterfactuals), np.float32)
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

    def add(self, o, s, a, r, o2, s2, done, c=None, c2=None, f=None, f2=None, a_cf=None, r_cf=None) -> None:
        """Add a batch of n transitions (leading axis n), overwriting the oldest when full. c, c2: the UAVs'
        coordinates [n, M, 2] before and after (zeros when not given); f, f2: the full-resolution glimpse channels
        [n, C_f, H, W] before and after (a buffer made with full_shape needs them); a_cf [n, K, M, A], r_cf [n, K]:
        the counterfactual joint actions and their rewards (a buffer made with counterfactuals needs them)."""
        n = len(r)
        j = (self.next + np.arange(n)) % self.capacity
        if ("f" in self.arrays) != (f is not None and f2 is not None):
            raise ValueError("pass f and f2 exactly when the buffer was made with full_shape")
        if ("a_cf" in self.arrays) != (a_cf is not None and r_cf is not None):
            raise ValueError("pass a_cf and r_cf exactly when the buffer was made with counterfactuals")
        if a_cf is not None:
            self.arrays["a_cf"][j], self.arrays["r_cf"][j] = a_cf, r_cf
        for tag, (oo, ss, cc, ff) in (("", (o, s, c, f)), ("2", (o2, s2, c2, f2))):
            shared, opos, spos = self._split(np.asarray(oo, np.float32), np.asarray(ss, np.float32))
            self.arrays["shared" + tag][j], self.arrays["opos" + tag][j], self.arrays["spos" + tag][j] = shared, opos, spos
            self.arrays["c" + tag][j] = 0.0 if cc is None else cc
            if ff is not None:
                self.arrays["f" + tag][j] = ff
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
        keys = ("a", "r", "d", "c", "c2") + (("f", "f2") if "f" in self.arrays else ()) \
            + (("a_cf", "r_cf") if "a_cf" in self.arrays else ())
        out = {"o": o, "s": s, "o2": o2, "s2": s2, **{k: self.arrays[k][idx] for k in keys}}
        out.update({k: out[k].astype(np.float32) for k in ("f", "f2") if k in out})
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
    """Shared actor and critic(s) (with target copies) for M agents; `act` for rollouts, `update` for learning."""

    def __init__(self, cfg: MADDPGConfig, obs_shape, state_shape, n_agents: int, action_dim: int = 2,
                 grid: tuple[int, int] | None = None, max_move: int | None = None):
        """grid (H, W cells) and max_move (cells): needed by the glimpse critic and the actor's local view only."""
        torch.manual_seed(cfg.seed)
        self.cfg, self.m, self.action_dim = cfg, n_agents, action_dim
        k, c = obs_shape[0], obs_shape[1]
        coord_dim = 2 * n_agents if cfg.position_inputs else 0
        enc = ENCODERS[cfg.encoder](c, cfg.width, cfg.dim, k)
        full = cfg.critic == "glimpse" or cfg.actor_glimpse
        if full and (grid is None or max_move is None):
            raise ValueError("a glimpse critic or actor needs the grid (H, W) and max_move: pass them to MADDPG")
        self.full_shape = (2 * k + 1, *grid) if full else None
        self.view_radius = cfg.glimpse_radius + max_move if cfg.actor_glimpse else 0
        self.cell_scale = torch.tensor([grid[0] - 1, grid[1] - 1], dtype=torch.float32) if full else None  # [0, 1] -> cells
        local = GlimpseFeatures(self.full_shape[0], cfg.width) if cfg.actor_glimpse else None
        self.actor = Actor(enc, n_agents, action_dim, cfg.actor_head, cfg.hidden, cfg.diffusion_steps, coord_dim, local)
        if cfg.critic == "glimpse":
            def make():
                return GlimpseCritic(state_shape[1], k, n_agents, action_dim, cfg.width, cfg.dim, cfg.hidden, coord_dim,
                                     self.full_shape[0], tuple(grid), max_move, cfg.glimpse_radius)
        else:
            def make():
                return Critic(state_shape[1], k, n_agents, action_dim, cfg.width, cfg.dim, cfg.hidden, coord_dim)
        self.critics = nn.ModuleList(make() for _ in range(2 if cfg.twin_critics else 1))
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

    def _coords(self, c: torch.Tensor | None, b: int) -> torch.Tensor | None:
        """[B, M, 2] coordinates -> [B·M, 2M], every UAV's for each agent's row (None without position inputs)."""
        if not self.cfg.position_inputs:
            return None
        if c is None:
            raise ValueError("this agent takes the UAVs' coordinates (position_inputs=True): pass them (coords_of(env))")
        return c.reshape(b, -1).repeat_interleave(self.m, dim=0)

    def _views(self, c: torch.Tensor | None, f: torch.Tensor | None) -> torch.Tensor | None:
        """[B·M, C_f, G, G]: each UAV's full-resolution window around its cell (actor_glimpse), else None.
        c: coordinates [B, M, 2] in [0, 1]; f: the glimpse channels [B, C_f, H, W]."""
        if not self.cfg.actor_glimpse:
            return None
        if f is None or c is None:
            raise ValueError("this actor sees a window around its UAV (actor_glimpse): pass the coordinates c and "
                             "the full-resolution channels f")
        return glimpse(f, c * self.cell_scale, self.view_radius).flatten(0, 1)

    def _pretanh(self, actor, o: torch.Tensor, c: torch.Tensor | None, differentiable: bool,
                 generator=None, f: torch.Tensor | None = None) -> torch.Tensor:
        """o [B, M, K, C, h, w] -> pre-tanh actions [B, M, A], every agent through the shared actor."""
        b = o.shape[0]
        ids = self.ids.repeat(b, 1)
        return actor.pretanh(o.flatten(0, 1), ids, self._coords(c, b), differentiable=differentiable,
                             generator=generator, window=self._views(c, f)).reshape(b, self.m, -1)

    def _q_each(self, critic, s, joints, c=None, f=None) -> torch.Tensor:
        """Q_i(s, joints[:, i]) for every agent i, in one critic call: joints [B, M, M, A] -> [B, M]. f: the
        full-resolution glimpse channels [B, C_f, H, W] (the glimpse critic only)."""
        b = s.shape[0]
        glimpse_critic = self.cfg.critic == "glimpse"
        if glimpse_critic and f is None:
            raise ValueError("critic 'glimpse': pass the full-resolution channels f")
        extra = (f,) if glimpse_critic else ()
        return critic(s.repeat_interleave(self.m, dim=0), joints.flatten(0, 1), self.ids.repeat(b, 1),
                      self._coords(c, b), *extra).reshape(b, self.m)

    def _q_all(self, critic, s, joint, c=None, f=None) -> torch.Tensor:
        """Q_i(s, joint) for every agent i, the same joint action [B, M, A] for all: [B, M]."""
        return self._q_each(critic, s, joint[:, None].expand(-1, self.m, -1, -1), c, f)

    def policy(self, o: np.ndarray, rng: np.random.Generator, c: np.ndarray | None = None,
               f: np.ndarray | None = None):
        """Pooled observations [n, M, K, C, h, w] (and coordinates [n, M, 2], and for an actor with a local view the
        glimpse channels [n, C_f, H, W]) -> (noiseless actions, pre-tanh) [n, M, A]."""
        gen = torch.Generator().manual_seed(int(rng.integers(2**31 - 1)))
        with torch.no_grad():
            pre = self._pretanh(self.actor, torch.from_numpy(o), None if c is None else torch.from_numpy(c),
                                differentiable=False, generator=gen,
                                f=None if f is None else torch.from_numpy(np.asarray(f, np.float32)))
        return torch.tanh(pre).numpy(), pre.numpy()

    def act(self, o: np.ndarray, sigma: float, rng: np.random.Generator, c: np.ndarray | None = None,
            f: np.ndarray | None = None) -> np.ndarray:
        """Actions [n, M, A]: the policy's with N(0, σ²) exploration, clipped to [−1, 1]."""
        a, _ = self.policy(o, rng, c, f)
        if sigma > 0:
            a = a + rng.normal(0.0, sigma, a.shape)
        return np.clip(a, -1.0, 1.0)

    def critic_target(self, batch: dict) -> torch.Tensor:
        """y = r + γ (1 − done) min_j Q'_j(s', ã'), [B, M]; done = the n_T-th slot (no bootstrap)."""
        cfg = self.cfg
        with torch.no_grad():
            a2 = torch.tanh(self._pretanh(self.actor_t, batch["o2"], batch.get("c2"), differentiable=False,
                                          f=batch.get("f2")))
            if cfg.target_noise > 0:
                noise = (torch.randn_like(a2) * cfg.target_noise).clamp(-cfg.target_noise_clip, cfg.target_noise_clip)
                a2 = (a2 + noise).clamp(-1.0, 1.0)
            q2 = torch.stack([self._q_all(q, batch["s2"], a2, batch.get("c2"), batch.get("f2"))
                              for q in self.critics_t]).min(dim=0).values
            return batch["r"][:, None] + cfg.gamma * (1 - batch["d"])[:, None] * q2

    def _counterfactual_loss(self, critic, batch: dict, y: torch.Tensor) -> torch.Tensor:
        """mean_k (Q_j(s, a'_k) − (r'_k + y − r))² over the agents j: the K counterfactual joint actions a'_k
        [B, K, M, A] share the executed transition's continuation y − r = γ (1 − done) min_j Q'_j(s', ã')."""
        b, k = batch["a_cf"].shape[:2]
        rep = lambda t: None if t is None else t.repeat_interleave(k, dim=0)  # noqa: E731
        q = self._q_all(critic, rep(batch["s"]), batch["a_cf"].flatten(0, 1), rep(batch.get("c")),
                        rep(batch.get("f"))).reshape(b, k, self.m)
        target = batch["r_cf"][:, :, None] + (y - batch["r"][:, None])[:, None]
        return F.mse_loss(q, target)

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
        qs = [self._q_all(q, batch["s"], batch["a"], batch.get("c"), batch.get("f")) for q in self.critics]
        losses = [F.mse_loss(q, y) for q in qs]
        cf_losses = [self._counterfactual_loss(q, batch, y) for q in self.critics] if "a_cf" in batch else []
        critic_norm = self._step(self.opt_critic, self.critics.parameters(), sum(losses) + sum(cf_losses))
        self.updates += 1
        out = {"losses/qf_loss": losses[0].item(), "losses/td_rms": float(np.sqrt(losses[0].item())),
               "losses/qf_values": qs[0].mean().item(), "losses/critic_grad_norm": critic_norm}
        if cf_losses:
            out["losses/counterfactual_loss"] = cf_losses[0].item()
        if not actor or self.updates % cfg.policy_delay:
            return out
        b = batch["s"].shape[0]
        pre = self._pretanh(self.actor, batch["o"], batch.get("c"), differentiable=True, f=batch.get("f"))  # all T steps
        new = torch.tanh(pre)
        own = self.ids.bool()[None, :, :, None]  # joints[:, i]: agent i's action from the actor, the others' from the buffer
        joints = torch.where(own, new[:, None], batch["a"][:, None])
        q_pi = self._q_each(self.critic, batch["s"], joints, batch.get("c"), batch.get("f"))
        actor_loss = -q_pi.mean()
        if cfg.actor_head == "diffusion" and cfg.bc_weight > 0:  # Diffusion-QL: −Q/|Q| + η L_d on replayed actions
            feats = self.actor.features(batch["o"].flatten(0, 1), self.ids.repeat(b, 1), self._coords(batch.get("c"), b),
                                        self._views(batch.get("c"), batch.get("f")))
            bc = self.actor.head.loss(feats, batch["a"].flatten(0, 1))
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


# fields added to MADDPGConfig after policies were saved, at the value that reproduces the training before them
ADDED_FIELDS = {"pretanh_free": 0.0,  # 0: the penalty on the whole square, as before the field
                "critic": "mlp", "glimpse_radius": 6, "actor_glimpse": False, "counterfactual_moves": 0}


def saved_config(saved: dict) -> dict:
    """A checkpoint's config, the fields added since it was written at the values of the training before them."""
    return {**{k: v for k, v in ADDED_FIELDS.items() if k not in saved}, **saved}


def pretanh_excess(pre: torch.Tensor, free: float) -> torch.Tensor:
    """mean(relu(|pre| − free)²): the pre-tanh actions' squared excess over `free` (free 0: mean(pre²), exactly)."""
    return (F.relu(pre.abs() - free) ** 2).mean()


def schedules(cfg: MADDPGConfig, episode: int) -> tuple[float, float]:
    """(exploration σ, learning-rate factor) at a training episode (0-based)."""
    frac = episode / cfg.episodes
    sigma = cfg.explore_sigma + (cfg.explore_sigma_min - cfg.explore_sigma) * min(1.0, frac / cfg.explore_fraction)
    lr = 1.0 if frac < cfg.lr_decay_from else max(0.0, (1 - frac) / (1 - cfg.lr_decay_from))
    return sigma, lr


def coords_of(env) -> np.ndarray:
    """The UAVs' cells as coordinates in [0, 1]: positions [n, M, 2] / (grid size − 1), float32."""
    return (np.asarray(env.positions, np.float32) / (np.asarray(env.shape, np.float32) - 1)).astype(np.float32)


class Trainer:
    """One resumable training run on `env` (CartographyVecEnv-like: reset(episodes), step(actions),
    observations(), state(), done, cumulative_mse(), positions, shape, and static_errors(episodes) for the
    "static" reward baseline) with episodes drawn from `episodes_pool` (the training split's indices).

    An iteration draws `n_envs` episodes, steps them to their n_T-th slot (updates once the buffer holds
    `learning_starts` transitions) and logs a row, diagnostics included (laeutils.planning.diagnostics).
    Every random draw comes from the run's numpy generator and torch's global generator, and both are in
    `state_dict`, so a run interrupted and resumed from a checkpoint (written between iterations) is
    bit-identical to an uninterrupted one. meta: plain values the run depends on beyond `cfg` (the reward
    checkpoint's digest); a checkpoint with other meta is not resumed."""

    def __init__(self, env, episodes_pool, cfg: MADDPGConfig, meta: dict | None = None):
        self.env, self.cfg, self.meta = env, cfg, dict(meta or {})
        self.pool_ids = np.asarray(episodes_pool)
        if self.pool_ids.ndim != 1 or len(self.pool_ids) == 0:
            raise ValueError(f"episodes_pool must be a non-empty 1-D list of training episodes, got {self.pool_ids.tolist()}")
        if cfg.reward_baseline == "static" and not hasattr(env, "static_errors"):
            raise ValueError("reward_baseline='static' needs an environment with static_errors(episodes); "
                             f"{type(env).__name__} has none: use reward_baseline='none'")
        self.rng = np.random.default_rng(cfg.seed)
        obs = pool(env.reset(self.pool_ids[:1]), cfg.pool)  # a probe for the shapes (draws nothing)
        state = pool(env.state(), cfg.pool)
        self.obs_shape, self.state_shape, self.n_agents = obs.shape[2:], state.shape[1:], obs.shape[1]
        self.agent = MADDPG(cfg, self.obs_shape, self.state_shape, self.n_agents, grid=tuple(env.shape),
                            max_move=getattr(env, "max_move", None))
        if cfg.counterfactual_moves:
            if not all(hasattr(env, k) for k in ("reconstruction_error", "maps", "max_move", "reward_offset")):
                raise ValueError(f"counterfactual_moves={cfg.counterfactual_moves} needs an environment that "
                                 f"reconstructs other placements (reconstruction_error, maps, max_move); "
                                 f"{type(env).__name__} has not")
            n_moves = (2 * env.max_move + 1) ** 2
            if cfg.counterfactual_moves > n_moves:
                raise ParamError(f"parameter 'MADDPGConfig.counterfactual_moves' = {cfg.counterfactual_moves} is not "
                                 f"allowed: at max_move {env.max_move} a UAV has {n_moves} moves")
        self.buffer = ReplayBuffer(cfg.buffer_size, self.obs_shape, self.state_shape, self.n_agents, 2,
                                   self.agent.full_shape, cfg.counterfactual_moves)
        self.log: list[dict] = []
        self.iteration, self.episodes_done, self.train_s = 0, 0, 0.0
        self.iterations = -(-cfg.episodes // cfg.n_envs)
        self._static: dict[int, np.ndarray] = {}  # episode -> Static UAVs' E_t per slot (a deterministic reward)
        self.reward_std: float | None = None  # the warm-up's reward std (reward_normalise), fixed once measured

    @property
    def finished(self) -> bool:
        return self.iteration >= self.iterations

    def static_errors(self, episodes: np.ndarray) -> np.ndarray:
        """E_t^Static [n, n_T] (dB²) of the episodes, computed once per episode."""
        todo = [e for e in dict.fromkeys(episodes.tolist()) if e not in self._static]
        if todo:
            for e, row in zip(todo, self.env.static_errors(np.asarray(todo))):
                self._static[e] = row
        return np.stack([self._static[e] for e in episodes.tolist()])

    def run_iteration(self) -> dict:
        """Train on one batch of n_envs episodes; -> its log row (CleanRL-style keys, and diagnostics/*)."""
        cfg, env, t0 = self.cfg, self.env, time.perf_counter()
        episodes = self.rng.choice(self.pool_ids, cfg.n_envs)
        obs = pool(env.reset(episodes), cfg.pool)
        state, full = self._states()
        coords = coords_of(env) if cfg.position_inputs else None
        static = self.static_errors(episodes) if cfg.reward_baseline == "static" else None
        sigma, lr = schedules(cfg, self.episodes_done)
        ret, losses, steps = np.zeros(cfg.n_envs), [], 0
        noiseless, pretanh, executed, rewards, transitions = [], [], [], [], []
        while not env.done:
            a0, pre = self.agent.policy(obs, self.rng, coords, full)
            if self.buffer.size < cfg.learning_starts:  # warm-up: uniform random moves
                a = self.rng.uniform(-1.0, 1.0, a0.shape)
            else:
                a = np.clip(a0 + self.rng.normal(0.0, sigma, a0.shape), -1.0, 1.0) if sigma > 0 else a0
            before = env.positions.copy()
            obs2, r, done = env.step(a)
            obs2, (state2, full2) = pool(obs2, cfg.pool), self._states()
            coords2 = coords_of(env) if cfg.position_inputs else None
            learn_r = self._learning_reward(static, env.errors[:, env.t], r)
            a_cf, r_cf = self._counterfactuals(before, a, static) if cfg.counterfactual_moves else (None, None)
            self.buffer.add(obs, state, a, learn_r, obs2, state2, np.full(len(r), done), coords, coords2, full, full2,
                            a_cf, r_cf)
            if cfg.reward_normalise and self.reward_std is None and self.buffer.size >= cfg.learning_starts:
                self._normalise_rewards()
            noiseless.append(a0), pretanh.append(pre), executed.append(a), rewards.append(learn_r)
            transitions.append((state, a, coords, full))
            ret, obs, state, coords, full, steps = ret + r, obs2, state2, coords2, full2, steps + 1
            if self.buffer.size >= max(cfg.learning_starts, 1):
                for _ in range(cfg.updates_per_step):
                    losses.append(self.agent.update(self.buffer.sample(self.rng, cfg.batch_size), lr,
                                                    actor=self.buffer.size >= cfg.actor_starts))
        self.iteration += 1
        self.episodes_done += cfg.n_envs
        dt = time.perf_counter() - t0
        self.train_s += dt
        row = {"iteration": self.iteration, "episodes": self.episodes_done, "charts/episodic_return": float(ret.mean()),
               "charts/cumulative_mse_db2": float(env.cumulative_mse().mean()), "charts/explore_sigma": sigma,
               "charts/lr_factor": lr, "charts/slot_steps_per_s": steps * cfg.n_envs / dt,
               "charts/updates_per_s": len(losses) / dt}
        if static is not None:
            row["charts/static_cumulative_mse_db2"] = float(static.sum(axis=1).mean())
        if self.reward_std is not None:
            row["charts/reward_std"] = self.reward_std
        row.update(rollout_stats(np.stack(noiseless), np.stack(pretanh), np.stack(executed), getattr(env, "max_move", 1)))
        row.update(value_stats(self._q_executed(transitions), discounted_returns(np.stack(rewards), cfg.gamma)))
        for k in dict.fromkeys(k for x in losses for k in x):
            row[k] = float(np.mean([x[k] for x in losses if k in x]))
        self.log.append(row)
        return row

    def _states(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(the pooled state [n, K, 4, h, w], the glimpse critic's full-resolution channels or None). The state's
        channels 2 (positions) and 3 (clock) pool as the observations' do."""
        raw = self.env.state()
        return pool(raw, self.cfg.pool), (glimpse_channels(raw) if self.agent.full_shape is not None else None)

    def _learning_reward(self, static: np.ndarray | None, errors: np.ndarray, env_reward: np.ndarray) -> np.ndarray:
        """What the agents learn from in the current slot: reward_scale × (E_t^Static − E_t) (static [n, n_T], errors
        E_t [n, ...] dB²) or × the environment's reward, divided by the warm-up's std once it is fixed."""
        t = self.env.t
        r = self.cfg.reward_scale * (static[:, t].reshape(-1, *[1] * (errors.ndim - 1)) - errors
                                     if static is not None else env_reward)
        return r if self.reward_std is None else r / self.reward_std

    def _counterfactuals(self, before: np.ndarray, a: np.ndarray, static) -> tuple[np.ndarray, np.ndarray]:
        """The step just taken, with one UAV per episode (drawn) flying K other moves instead (counterfactual_moves):
        (joint actions a' [n, K, M, A], their learning rewards [n, K]) in the slot just sensed. before: the positions
        [n, M, 2] before the step; a: the executed actions [n, M, A]."""
        env, k = self.env, self.cfg.counterfactual_moves
        n, m = a.shape[:2]
        moves = local_moves(env.max_move)
        uav = self.rng.integers(0, m, n)
        pick = np.stack([self.rng.choice(len(moves), k, replace=False) for _ in range(n)])  # [n, K]
        a_cf = np.repeat(np.asarray(a, np.float64)[:, None], k, axis=1)
        a_cf[np.arange(n)[:, None], np.arange(k)[None], uav[:, None]] = moves[pick] / env.max_move
        pos = apply_moves(np.repeat(before, k, axis=0), a_cf.reshape(n * k, m, -1), env.max_move, tuple(env.shape))
        err = env.reconstruction_error(pos, np.asarray(env.maps[np.repeat(env.episodes, k), env.t]))[0].reshape(n, k)
        r_cf = self._learning_reward(static, err, env.reward_offset - err)
        return a_cf.astype(np.float32), r_cf.astype(np.float32)

    def _normalise_rewards(self) -> None:
        """Fix the reward std from the warm-up's transitions and rescale those already stored (and their
        counterfactual rewards)."""
        stored = self.buffer.arrays["r"][: self.buffer.size]
        self.reward_std = float(stored.std()) if stored.std() > 0 else 1.0
        stored /= self.reward_std
        if "r_cf" in self.buffer.arrays:
            self.buffer.arrays["r_cf"][: self.buffer.size] /= self.reward_std

    def _q_executed(self, transitions) -> np.ndarray:
        """Q_1(s_t, a_t) (mean over the agents) of this iteration's executed transitions, [S, n]."""
        with torch.no_grad():
            return np.stack([self.agent._q_all(self.agent.critic, torch.from_numpy(s), torch.from_numpy(a).float(),
                                               None if c is None else torch.from_numpy(c),
                                               None if f is None else torch.from_numpy(f.astype(np.float32)))
                             .mean(dim=1).numpy() for s, a, c, f in transitions])

    def train(self, checkpoint: Path | None = None, checkpoint_every: int = 25, progress: bool = True,
              desc: str = "MADDPG", stop_after: int | None = None, on_mismatch: str = "raise",
              live_log: Path | None = None) -> "Trainer":
        """Run the remaining iterations (resuming from `checkpoint` if it exists), writing `checkpoint`
        every `checkpoint_every` iterations and at the end. stop_after: stop after that many iterations
        of this call (to test an interruption). A checkpoint with other `meta` raises CheckpointError
        (on_mismatch="raise") or is ignored, training from scratch ("restart"). live_log: a CSV rewritten
        after every iteration with the whole log (diagnostics included); the bar shows the episode return."""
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
        steps = bar(todo, desc=f"{desc}: training iterations ({self.cfg.n_envs} episodes each)", disable=not progress,
                    initial=self.iteration, total=self.iterations)
        for _ in steps:
            row = self.run_iteration()
            if hasattr(steps, "set_postfix"):
                steps.set_postfix(ret=f"{row['charts/episodic_return']:.1f}", sat=f"{row['diagnostics/saturated_share']:.0%}",
                                  refresh=False)
            if live_log is not None:
                write_csv(live_log, self.log)
            if checkpoint is not None and (self.iteration % checkpoint_every == 0 or self.finished):
                save_checkpoint(Path(checkpoint), self.state_dict())
        self.train_s_this_call = self.train_s - resumed_s
        return self

    def state_dict(self) -> dict:
        a = self.agent
        return {"kind": "maddpg-trainer", "config": asdict(self.cfg), "meta": self.meta, "iteration": self.iteration,
                "episodes_done": self.episodes_done, "train_s": self.train_s, "log": self.log, "updates": a.updates,
                "reward_std": self.reward_std,
                "nets": {k: getattr(a, k).state_dict() for k in ("actor", "critics", "actor_t", "critics_t")},
                "opts": {"actor": a.opt_actor.state_dict(), "critic": a.opt_critic.state_dict()},
                "rng": {"numpy": self.rng.bit_generator.state, "torch": torch.get_rng_state()},
                "buffer": self.buffer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        saved = saved_config(state["config"])
        if saved != asdict(self.cfg):
            diff = {k: (v, asdict(self.cfg).get(k)) for k, v in saved.items() if asdict(self.cfg).get(k) != v}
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
        a.updates = int(state["updates"])
        self.reward_std = state["reward_std"]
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

    @property
    def uses_rng(self) -> bool:
        """MADP's DDPM samples its move from noise drawn from rng; a deterministic actor draws nothing."""
        return self.agent.cfg.actor_head == "diffusion"

    def act(self, env, obs, rng):
        full = glimpse_channels(env.state()) if self.agent.cfg.actor_glimpse else None
        return self.agent.act(pool(obs, self.agent.cfg.pool), 0.0, rng,
                              coords_of(env) if self.agent.cfg.position_inputs else None, full)
