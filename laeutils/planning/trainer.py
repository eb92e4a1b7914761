"""MADDPG's training loop (Section IV-B, Algorithm 2), its resumable checkpoints and the planner adapter.

    trainer = Trainer(env, train_episodes, MADDPGConfig(...), meta={...})
    trainer.train(checkpoint=path)        resumes from `path` if it exists; bit-identical to an uninterrupted run
    planner = LearnedPlanner(trainer.agent, "MADP", "madp")    a trained actor behind the Planner API

The agent and its hyperparameters are `maddpg.py`, the replay buffer `replay.py`.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from laeutils.core.checkpoint import DIGEST_KEY, CheckpointError, save_checkpoint, state_digest
from laeutils.core.paths import rel
from laeutils.core.progress import bar
from laeutils.planning.diagnostics import discounted_returns, rollout_stats, value_stats, write_csv
from laeutils.planning.maddpg import MADDPG, MADDPGConfig, schedules
from laeutils.planning.networks import pool
from laeutils.planning.planners import Planner
from laeutils.planning.replay import ReplayBuffer


def saved_config(saved: dict) -> dict:
    """A checkpoint's config, checked to hold exactly MADDPGConfig's fields. A field today's config lacks (an
    experiment that left the package, `studies/`) or one it has that the checkpoint lacks (saved before the field)
    raises CheckpointError naming them: that checkpoint was trained by other code, so it is neither resumed nor
    reused."""
    fields = {f.name for f in dataclasses.fields(MADDPGConfig)}
    unknown, missing = sorted(set(saved) - fields), sorted(fields - set(saved))
    if unknown or missing:
        words = [f"fields MADDPGConfig lacks: {unknown}"] * bool(unknown) + [f"without {missing}"] * bool(missing)
        raise CheckpointError(f"this checkpoint was saved by other code (its config has {'; '.join(words)}): "
                              "retrain it (delete it and rerun its stage)")
    return dict(saved)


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
        self.agent = MADDPG(cfg, self.obs_shape, self.state_shape, self.n_agents)
        self.buffer = ReplayBuffer(cfg.buffer_size, self.obs_shape, self.state_shape, self.n_agents, 2)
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
        state = self._state()
        coords = coords_of(env) if cfg.position_inputs else None
        static = self.static_errors(episodes) if cfg.reward_baseline == "static" else None
        sigma, lr = schedules(cfg, self.episodes_done)
        ret, losses, steps = np.zeros(cfg.n_envs), [], 0
        noiseless, pretanh, executed, rewards, transitions = [], [], [], [], []
        while not env.done:
            a0, pre = self.agent.policy(obs, self.rng, coords)
            if self.buffer.size < cfg.learning_starts:  # warm-up: uniform random moves
                a = self.rng.uniform(-1.0, 1.0, a0.shape)
            else:
                a = np.clip(a0 + self.rng.normal(0.0, sigma, a0.shape), -1.0, 1.0) if sigma > 0 else a0
            obs2, r, done = env.step(a)
            obs2, state2 = pool(obs2, cfg.pool), self._state()
            coords2 = coords_of(env) if cfg.position_inputs else None
            learn_r = self._learning_reward(static, env.errors[:, env.t], r)
            self.buffer.add(obs, state, a, learn_r, obs2, state2, np.full(len(r), done), coords, coords2)
            if cfg.reward_normalise and self.reward_std is None and self.buffer.size >= cfg.learning_starts:
                self._normalise_rewards()
            noiseless.append(a0), pretanh.append(pre), executed.append(a), rewards.append(learn_r)
            transitions.append((state, a, coords))
            ret, obs, state, coords, steps = ret + r, obs2, state2, coords2, steps + 1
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

    def _state(self) -> np.ndarray:
        """The pooled state [n, K, 4, h, w]; its channels 2 (positions) and 3 (clock) pool as the observations' do."""
        return pool(self.env.state(), self.cfg.pool)

    def _learning_reward(self, static: np.ndarray | None, errors: np.ndarray, env_reward: np.ndarray) -> np.ndarray:
        """What the agents learn from in the current slot: reward_scale × (E_t^Static − E_t) (static [n, n_T], errors
        E_t [n, ...] dB²) or × the environment's reward, divided by the warm-up's std once it is fixed."""
        t = self.env.t
        r = self.cfg.reward_scale * (static[:, t].reshape(-1, *[1] * (errors.ndim - 1)) - errors
                                     if static is not None else env_reward)
        return r if self.reward_std is None else r / self.reward_std

    def _normalise_rewards(self) -> None:
        """Fix the reward std from the warm-up's transitions and rescale those already stored."""
        stored = self.buffer.arrays["r"][: self.buffer.size]
        self.reward_std = float(stored.std()) if stored.std() > 0 else 1.0
        stored /= self.reward_std

    def _q_executed(self, transitions) -> np.ndarray:
        """Q_1(s_t, a_t) (mean over the agents) of this iteration's executed transitions, [S, n]."""
        with torch.no_grad():
            return np.stack([self.agent.q_all(self.agent.critic, torch.from_numpy(s), torch.from_numpy(a).float(),
                                              None if c is None else torch.from_numpy(c)).mean(dim=1).numpy()
                             for s, a, c in transitions])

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
        return self.agent.act(pool(obs, self.agent.cfg.pool), 0.0, rng,
                              coords_of(env) if self.agent.cfg.position_inputs else None)
