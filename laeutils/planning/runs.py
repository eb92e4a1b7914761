"""Training runs of the learned planners (notebook 07, one DVC stage `train_planner@<run>` per entry of
`planner_runs`), their saved policies, and the collection of all runs (notebook 08).

    PLANNERS                      slug -> (paper name, encoder, actor head)
    run_params(params, run)       the parameters of one run: `planning` with its reward, spacing, UAVs
    config_for(params, run)       its MADDPGConfig (`planner_training` + the planner's encoder/head + seed)
    reward_identity(run, data)    the reward reconstructor a run trains against: its kind and checkpoint's sha256
    save_policy / load_policy     the trained actor and critic with their settings (sha256-checked)
    policy_mismatch(state, ...)   why a saved policy is not the active run's finished training (None: it is)
    train_run(params, name, data) train one run (resuming an interrupted one), save its policy
    evaluate_saved(...)           a saved policy's cumulative MSE on the test episodes under each reward
                                  reconstructor, through its cache (the pool computes it beside the training)
    curve_rows(log)               the training log as table rows (results/planners/<run>/curve.csv)
    collect(runs_dir, names)      every run's metrics.json, in `planner_runs` order
"""
from __future__ import annotations

import copy
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from laeutils.core import shipped
from laeutils.core.checkpoint import CheckpointError, save_checkpoint
from laeutils.core.io import load_json, sha256_file
from laeutils.core.params import run_episodes
from laeutils.core.paths import input_dir, rel, seed_from_pipeline
from laeutils.planning.cache import cache_for, file_digest
from laeutils.planning.diagnostics import curve_rows  # noqa: F401 (notebook 07)
from laeutils.planning.evaluation import KEPT, cached
from laeutils.planning.maddpg import MADDPG, MADDPGConfig
from laeutils.planning.planners import evaluate_planner
from laeutils.planning.rewards import CHECKPOINTS, make_env
from laeutils.planning.trainer import LearnedPlanner, Trainer, load_verified, saved_config
from laeutils.world import dataset as D

PLANNERS = {  # slug: (the paper's name, state encoder, actor head)
    "madp": ("MADP", "attention", "diffusion"),
    "cnn_attention": ("MADDPG-CNN-Attention", "attention", "deterministic"),
    "cnn": ("MADDPG-CNN", "cnn", "deterministic"),
}


def run_params(params: dict, run: dict) -> dict:
    """`params` with the run's reward reconstructor, static spacing and UAV count in its `planning` section."""
    out = copy.deepcopy(params)
    out["planning"].update(reward_reconstructor=run["reward"], static_spacing=run["static_spacing"], n_uavs=run["n_uavs"])
    return out


def config_for(params: dict, run: dict) -> MADDPGConfig:
    """The MADDPGConfig of one run: every `planner_training` value (episodes: the run's own where it sets them),
    the planner's encoder and head, the run's seed."""
    if run["planner"] not in PLANNERS:
        raise ValueError(f"planner {run['planner']!r} is not one of {list(PLANNERS)}")
    _, encoder, head = PLANNERS[run["planner"]]
    return MADDPGConfig.of(params["planner_training"], encoder=encoder, actor_head=head, seed=run["seed"],
                           episodes=run_episodes(params, run))


def reward_identity(run: dict, data: Path) -> dict:
    """{"reward": kind, "checkpoint_sha256": the reward reconstructor's checkpoint digest (None for TPS, kriging)}:
    a policy trained against one RecMAE checkpoint is not reused once that checkpoint is retrained."""
    kind = run["reward"]
    sha = sha256_file(input_dir(Path(data), CHECKPOINTS[kind]) / "checkpoint.pt") if kind in CHECKPOINTS else None
    return {"reward": kind, "checkpoint_sha256": sha}


def save_policy(path: Path, trainer: Trainer, run: dict, reward: dict | None = None) -> None:
    """The trained networks (actor, critic), the training log and what rebuilds them, atomically, with a sha256.
    reward: the run's reward_identity (what it was trained against)."""
    state = {"kind": "maddpg-policy", "run": dict(run), "reward_identity": reward, "config": asdict(trainer.cfg),
             "shapes": {"obs": list(trainer.obs_shape), "state": list(trainer.state_shape), "n_agents": trainer.n_agents,
                        "grid": list(trainer.env.shape), "max_move": getattr(trainer.env, "max_move", None)},
             "actor": trainer.agent.actor.state_dict(), "critic": trainer.agent.critic.state_dict(),
             "episodes_done": trainer.episodes_done, "finished": trainer.finished, "train_s": trainer.train_s,
             "threads": torch.get_num_threads(), "log": trainer.log}
    save_checkpoint(Path(path), state)


def _load_policy_state(path: Path) -> dict:
    return load_verified(path, "maddpg-policy", "policy")


def _planner_from(state: dict) -> LearnedPlanner:
    cfg, sh = MADDPGConfig(**saved_config(state["config"])), state["shapes"]
    agent = MADDPG(cfg, tuple(sh["obs"]), tuple(sh["state"]), sh["n_agents"])
    agent.actor.load_state_dict(state["actor"])
    agent.critic.load_state_dict(state["critic"])
    return LearnedPlanner(agent, PLANNERS[state["run"]["planner"]][0], state["run"]["planner"])


def load_policy(path: Path) -> LearnedPlanner:
    """A saved policy behind the Planner API (name and slug from PLANNERS)."""
    return _planner_from(_load_policy_state(path))


def policy_mismatch(state: dict, run: dict, cfg: MADDPGConfig, reward: dict) -> str | None:
    """Why a saved policy is not the finished training of `run` with `cfg` against `reward`, or None if it is."""
    try:
        saved = saved_config(state["config"])
    except CheckpointError as e:  # trained with an experiment the package no longer has
        return str(e)
    diffs = (shipped.differing(state["run"], dict(run), "run")
             + shipped.differing(saved, asdict(cfg), "config")
             + shipped.differing(state.get("reward_identity") or {}, reward, "reward"))
    if not diffs and not state.get("finished"):
        diffs = [f"its training stopped at episode {state.get('episodes_done')} of {cfg.episodes}"]
    return shipped.reason(diffs)


def train_run(params: dict, name: str, data: Path, progress: bool = True, live_log: Path | None = None) -> dict:
    """Train `planner_runs[name]` on the training split and save its policy to data/planners/<name>/policy.pt.

    A finished policy there with the same run, settings and reward checkpoint (reward_identity) is reused (no
    retraining: like the reconstructors' persisted checkpoints; delete the folder to retrain), and so is a shipped
    one (`laeutils.core.shipped`) when there is none; a run by hand
    (data = scratch/data) starts from a copy of the pipeline's. An interrupted run resumes from
    data/planner_checkpoints/<name>/resume.pt if it was written against the same reward checkpoint (else it
    starts afresh); the file is dropped once the policy is saved (it holds the replay buffer: hundreds of MB).
    live_log: a CSV of the log (diagnostics included) rewritten after every iteration (results/planners/<run>/
    diagnostics.csv in the pipeline, for `dvc plots show` while it trains).
    -> {"planner", "log", "train_s", "train_s_this_run", "episodes", "reused", "threads" (torch's, while it trained)}."""
    run, cfg = params["planner_runs"][name], config_for(params, params["planner_runs"][name])
    seed_from_pipeline(Path(data), f"planners/{name}")  # a run by hand reuses the pipeline's finished policy
    policy, reward = Path(data) / "planners" / name / "policy.pt", reward_identity(run, data)
    shipped.adopt(policy, lambda s: policy_mismatch(s, run, cfg, reward))  # a fresh clone: the shipped policy
    if policy.is_file():
        state = _load_policy_state(policy)
        if policy_mismatch(state, run, cfg, reward) is None:
            return {"planner": _planner_from(state), "log": state["log"], "train_s": state["train_s"],
                    "train_s_this_run": 0.0, "episodes": state["episodes_done"], "reused": True,
                    "threads": state.get("threads")}
    train = D.load_split(input_dir(Path(data), "dataset"), "train", params)
    maps = np.asarray(train.maps)
    env = make_env(run_params(params, run), maps, run["reward"], data)
    trainer = Trainer(env, np.arange(len(maps)), cfg, meta={"reward_identity": reward})
    resume = Path(data) / "planner_checkpoints" / name / "resume.pt"
    label = f"{PLANNERS[run['planner']][0]} seed {run['seed']} ({run['reward']} reward)"
    trainer.train(resume, params["planner_training"]["checkpoint_every"], progress=progress, desc=label,
                  on_mismatch="restart", live_log=live_log)
    save_policy(policy, trainer, run, reward)
    resume.unlink(missing_ok=True)
    if resume.parent.is_dir() and not any(resume.parent.iterdir()):
        resume.parent.rmdir()
    return {"planner": load_policy(policy), "log": trainer.log, "train_s": trainer.train_s,
            "train_s_this_run": trainer.train_s_this_call, "episodes": trainer.episodes_done, "reused": False,
            "threads": torch.get_num_threads()}


def evaluation_cache(data: Path, name: str):
    """The cache of run `name`'s test evaluation: data/planners/<name>/evaluation/ (shipped beside its policy)."""
    return cache_for(Path(data), f"planners/{name}/evaluation")


def evaluate_saved(params: dict, name: str, maps: np.ndarray, data: Path, cache=None, rewards=None,
                   progress: bool = True) -> dict:
    """Run `name`'s saved policy (data/planners/<name>/policy.pt) on the test `maps` with the run's spacing and UAVs,
    `planning.repeats` repeats, under each reward reconstructor of `rewards` (default `planning.rewards`): {reward: {per_slot_mse
    [episodes, repeats, n_T] dB², cumulative_mse [episodes, repeats], cumulative_mse_mean, cumulative_mse_std}},
    each reward's result through `cache` (default evaluation_cache) under the policy's sha256, the maps and the code."""
    run = params["planner_runs"][name]
    policy = input_dir(Path(data), f"planners/{name}") / "policy.pt"
    cache = evaluation_cache(data, name) if cache is None else cache
    out = {}
    for kind in params["planning"]["rewards"] if rewards is None else rewards:
        rp = run_params(params, {**run, "reward": kind})

        def compute(rp=rp, kind=kind):
            res = evaluate_planner(load_policy(policy), make_env(rp, maps, kind, data), np.arange(len(maps)),
                                   rp["planning"]["repeats"], rp["planning"]["seed"], progress=progress)
            return {k: res[k] for k in KEPT}

        out[kind] = cached(cache, rp, data, maps, kind, "policy", compute, repeats=rp["planning"]["repeats"],
                           seed=rp["planning"]["seed"], policy=file_digest(policy))
    return out


def collect(runs_dir: Path, names) -> dict:
    """{run name: its metrics.json} for the given runs (results/planners/<run>/metrics.json); a missing one is an error."""
    out = {}
    for name in names:
        f = Path(runs_dir) / name / "metrics.json"
        if not f.is_file():
            raise FileNotFoundError(f"{rel(f)} is missing: run `dvc repro train_planner@{name}`")
        out[name] = load_json(f)
    return out
