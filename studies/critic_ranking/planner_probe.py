"""Does a trained planner's move depend on the state? The fixed-noise probe of issue 24.

    .venv/bin/python -m studies.critic_ranking.planner_probe [--runs madp-stage1-s0 cnn-stage1-s0 ...] [--test-episodes 10]
        [--draws 16] [--threads 1]

For each saved policy (data/planners/<run>/policy.pt): fly it on the first test episodes (its own spacing, UAVs
and training reward; noise seeds as in the evaluation), record every slot's observation, then sample the actor
on all those states with the same K noise draws (`studies/critic_ranking/probe.py`). The same probe on the untrained
actor (same config and seed) is the reference: a trained actor whose spread across states is far below its
initial one has learned to ignore the state. Writes studies/critic_ranking/results/planner_probe.json (and .md).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from laeutils.core import io
from laeutils.core import params as P
from laeutils.core.paths import input_dir, project_root
from laeutils.pipeline import runtime
from laeutils.planning.maddpg import MADDPG, MADDPGConfig
from laeutils.planning.networks import pool
from laeutils.planning.planners import Planner, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.runs import load_policy, run_params
from laeutils.planning.trainer import coords_of, load_verified, saved_config
from laeutils.reporting.text import md_table, num
from laeutils.world import dataset as D
from studies.critic_ranking.probe import fixed_noise_pretanh, state_dependence

DEFAULT_RUNS = ["madp-stage1-s0", "madp-stage1-s1", "madp-stage1-s2", "cnn_attention-stage1-s0",
                "cnn_attention-stage1-s1", "cnn_attention-stage1-s2", "cnn-stage1-s0", "cnn-stage1-s1", "cnn-stage1-s2"]


class Recording(Planner):
    """A learned planner that keeps the pooled observations [n, M, K, C, h, w] and coordinates it acted on."""

    def __init__(self, inner):
        self.inner, self.name, self.slug, self.uses_rng = inner, inner.name, inner.slug, inner.uses_rng
        self.obs, self.coords = [], []

    def act(self, env, obs, rng):
        self.obs.append(pool(obs, self.inner.agent.cfg.pool))
        self.coords.append(coords_of(env))
        return self.inner.act(env, obs, rng)


def probe(agent: MADDPG, obs: np.ndarray, coords: np.ndarray, episodes: int, draws: int, max_move: int) -> dict:
    """obs [S, M, K, C, h, w], coords [S, M, 2], S = slots × episodes (slot slowest) -> {"states": state_dependence
    over every state of one UAV, "episodes": over the episodes at one slot and UAV}, each averaged over its groups.
    A fixed move per UAV scores 0 in both; a fixed move sequence (open loop: the same in every episode, since every
    episode starts from the same formation) scores 0 across episodes."""
    s, m = obs.shape[:2]
    o = torch.from_numpy(obs).flatten(0, 1)
    ids = agent.ids.repeat(s, 1)
    c = agent.coords(torch.from_numpy(coords), s) if agent.cfg.position_inputs else None
    pre = fixed_noise_pretanh(agent.actor, o, ids, c, range(draws))  # [K, S·M, A], the agent index fastest
    pre = pre.reshape(len(pre), s // episodes, episodes, m, -1)  # [K, slots, episodes, M, A]
    groups = {"states": [pre[:, :, :, i].reshape(len(pre), -1, pre.shape[-1]) for i in range(m)],
              "episodes": [pre[:, t, :, i] for t in range(pre.shape[1]) for i in range(m)]}
    out = {}
    for key, parts in groups.items():
        each = [state_dependence(p, max_move) for p in parts]
        out[key] = {k: float(np.mean([e[k] for e in each])) for k in each[0]}
    return out


def first_test_maps(n: int, threads: int) -> tuple[dict, Path, np.ndarray]:
    """Threads set; -> (the project's params, its data/ folder, the first n test episodes' maps [n, n_T, T, H, W])."""
    runtime.configure(threads)
    params, data = P.load(), project_root() / "data"
    test = D.load_split(input_dir(data, "dataset"), "test", params)
    return params, data, np.asarray(test.maps)[:n]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", nargs="+", default=DEFAULT_RUNS)
    ap.add_argument("--test-episodes", type=int, default=10)
    ap.add_argument("--draws", type=int, default=16, help="noise draws K shared by all states (MADP only)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    params, data, maps = first_test_maps(args.test_episodes, args.threads)
    out = {"test_episodes": len(maps), "draws": args.draws, "runs": {}}
    for name in args.runs:
        run = params["planner_runs"][name]
        rp = run_params(params, run)
        path = input_dir(data, f"planners/{name}") / "policy.pt"
        planner, state = Recording(load_policy(path)), load_verified(path, "maddpg-policy", "policy")
        res = evaluate_planner(planner, make_env(rp, maps, run["reward"], data), np.arange(len(maps)), 1,
                               rp["planning"]["seed"], progress=False)
        obs, coords = np.concatenate(planner.obs), np.concatenate(planner.coords)
        agent, sh = planner.inner.agent, state["shapes"]
        fresh = MADDPG(MADDPGConfig(**saved_config(state["config"])), tuple(sh["obs"]), tuple(sh["state"]), sh["n_agents"])
        mm = rp["planning"]["max_move"]
        out["runs"][name] = {"cumulative_mse_db2": res["cumulative_mse_mean"], "states": len(obs),
                             "trained": probe(agent, obs, coords, len(maps), args.draws, mm),
                             "untrained": probe(fresh, obs, coords, len(maps), args.draws, mm)}
        t, u = out["runs"][name]["trained"], out["runs"][name]["untrained"]
        print(f"{name}: {res['cumulative_mse_mean']:.2f} dB²; action std across states "
              f"{t['states']['action_std_states']:.3f} (untrained {u['states']['action_std_states']:.3f}), across "
              f"episodes at one slot {t['episodes']['action_std_states']:.3f}, across noise "
              f"{t['states']['action_std_noise']:.3f}; moves off the mode at one slot "
              f"{t['episodes']['move_off_mode_share']:.0%}", flush=True)
    dest = project_root() / "studies" / "critic_ranking" / "results" / "planner_probe"
    io.save_json(dest.with_suffix(".json"), out)
    rows = [{"run": n, **r} for n, r in out["runs"].items()]
    cols = {"run": lambda r: r["run"], "test cum. MSE (dB²)": lambda r: num(r["cumulative_mse_db2"]),
            "a std across states": lambda r: num(r["trained"]["states"]["action_std_states"], ".3f"),
            "untrained": lambda r: num(r["untrained"]["states"]["action_std_states"], ".3f"),
            "across episodes (one slot)": lambda r: num(r["trained"]["episodes"]["action_std_states"], ".3f"),
            "untrained ": lambda r: num(r["untrained"]["episodes"]["action_std_states"], ".3f"),
            "across noise": lambda r: num(r["trained"]["states"]["action_std_noise"], ".3f"),
            "moves off the slot's mode": lambda r: num(r["trained"]["episodes"]["move_off_mode_share"], ".0%"),
            "saturated": lambda r: num(r["trained"]["states"]["saturated_share"], ".0%")}
    io.atomic_write_text(dest.with_suffix(".md"), "\n".join([
        "# Fixed-noise probe of the learned planners' state dependence", "",
        f"Generated by `python -m studies.critic_ranking.planner_probe` "
        f"(profile `{params['profile']}`): each policy flown on the first "
        f"{len(maps)} test episodes, then sampled on every (slot, UAV) state it met with {args.draws} noise draws shared "
        "by all states (the deterministic actors: one). 'a' is the action in [−1, 1] per axis; a move is "
        "rint(a · max_move) cells. Spreads are stds per UAV, averaged over the UAVs: 'across states' over every "
        "(slot, episode) it met, 'across episodes' over the episodes at one slot (averaged over slots; a fixed move "
        "sequence, like the open-loop yardstick, scores 0 there, since every episode starts from the same "
        "formation), 'across noise' over the draws at one state (0 for the deterministic actors).", "",
        *md_table(rows, cols), ""]))


if __name__ == "__main__":
    main()
