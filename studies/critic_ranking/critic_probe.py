"""Does the critic rank a UAV's moves as the ground truth does? The critic probe of issue 24.

    .venv/bin/python -m studies.critic_ranking.critic_probe [--runs madp-stage1-s0 cnn-stage1-s0 ...] [--test-episodes 10]
        [--threads 1]

The fixed-noise probe (`planner_probe.py`) showed that every trained actor's move depends on the state, yet MADP
is level with the open-loop yardstick. An actor can only use what it observes where its critic tells the moves
apart. For each saved policy (data/planners/<run>/policy.pt): fly it on the first test episodes (its own
spacing, UAVs and training reward; noise seeds as in the evaluation) and, at every slot, for every UAV i, score
all (2·max_move + 1)² moves of UAV i (the others flying the policy's moves) two ways
(`studies/critic_ranking/probe.py`):
  - the truth one slot ahead: the next slot's error E_{t+1} (dB²) if UAV i flew that move;
  - the critic the actor follows: Q_i(s_t, a) with UAV i's action replaced by that move.
It reports their rank correlation, how often the critic's best move is a best move, and the regrets (dB² above
the best move) of the critic's best move, the policy's own move and a uniform pick. The one-step truth is not
all the critic values (it looks further ahead), so agreement below 1 is expected; agreement near 0 means the
actor has no signal from its critic to follow. Writes studies/critic_ranking/results/critic_probe.json (and .md).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from laeutils.core import io
from laeutils.core.paths import input_dir, project_root
from laeutils.planning.networks import pool
from laeutils.planning.planners import Planner, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.runs import load_policy, run_params
from laeutils.planning.sensors import local_moves
from laeutils.planning.trainer import coords_of
from laeutils.reporting.text import md_table, num
from studies.critic_ranking.planner_probe import DEFAULT_RUNS, first_test_maps
from studies.critic_ranking.probe import candidate_errors, critic_values, move_agreement


class Scoring(Planner):
    """A learned planner that, before each of its moves, scores every candidate move of every UAV by the truth
    and by its critic; `q`, `err` [S, C] and `chosen` [S] collect them, S = slots × UAVs × episodes."""

    def __init__(self, inner):
        self.inner, self.name, self.slug, self.uses_rng = inner, inner.name, inner.slug, inner.uses_rng
        self.q, self.err, self.chosen, self.slot = [], [], [], []

    def act(self, env, obs, rng):
        a = self.inner.act(env, obs, rng)  # the policy's move, drawing from rng as the evaluation does
        agent = self.inner.agent
        cand = local_moves(env.max_move)  # every move within ±max_move cells, staying first
        index = {tuple(m): k for k, m in enumerate(cand.tolist())}
        moves = np.rint(np.clip(a, -1, 1) * env.max_move).astype(np.int64)  # [n, M, 2] cells (before the grid clip)
        s = pool(env.state(), agent.cfg.pool)
        c = coords_of(env) if agent.cfg.position_inputs else None
        for i in range(env.n_uavs):
            self.err.append(candidate_errors(env, moves, i, cand))
            self.q.append(critic_values(agent, s, a, c, i, (cand / env.max_move).astype(np.float32)))
            self.chosen.append(np.array([index[tuple(m)] for m in moves[:, i].tolist()]))
            self.slot.append(np.full(len(moves), env.t))
        return a

    def collected(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q [S, C], err [S, C], chosen [S], slot [S]) over every scored state so far."""
        return tuple(np.concatenate(x) for x in (self.q, self.err, self.chosen, self.slot))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", nargs="+", default=DEFAULT_RUNS)
    ap.add_argument("--test-episodes", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    params, data, maps = first_test_maps(args.test_episodes, args.threads)
    out = {"test_episodes": len(maps), "runs": {}}
    for name in args.runs:
        if name not in params["planner_runs"]:
            raise SystemExit(f"--runs: {name!r} is not an entry of planner_runs ({', '.join(params['planner_runs'])})")
        t0 = time.perf_counter()
        run = params["planner_runs"][name]
        rp = run_params(params, run)
        planner = Scoring(load_policy(input_dir(data, f"planners/{name}") / "policy.pt"))
        res = evaluate_planner(planner, make_env(rp, maps, run["reward"], data), np.arange(len(maps)), 1,
                               rp["planning"]["seed"], progress=False)
        q, err, chosen, slot = planner.collected()
        per_slot = {int(t): move_agreement(q[slot == t], err[slot == t], chosen[slot == t])["spearman"]
                    for t in np.unique(slot)}
        out["runs"][name] = {"cumulative_mse_db2": res["cumulative_mse_mean"], "reward": run["reward"],
                             **move_agreement(q, err, chosen), "spearman_per_slot": per_slot,
                             "seconds": round(time.perf_counter() - t0, 1)}
        r = out["runs"][name]
        print(f"{name}: {r['cumulative_mse_db2']:.2f} dB²; rank correlation {r['spearman']:.3f}, critic's best "
              f"a best move {r['top1_share']:.0%}; regret (dB²): critic {r['regret_critic_db2']:.3f}, policy "
              f"{r['regret_policy_db2']:.3f}, uniform {r['regret_uniform_db2']:.3f} ({r['seconds']:.0f} s)", flush=True)
    dest = project_root() / "studies" / "critic_ranking" / "results" / "critic_probe"
    io.save_json(dest.with_suffix(".json"), out)
    rows = [{"run": n, **r} for n, r in out["runs"].items()]
    cols = {"run": lambda r: r["run"], "test cum. MSE (dB²)": lambda r: num(r["cumulative_mse_db2"]),
            "rank corr. Q vs −E_{t+1}": lambda r: num(r["spearman"], ".3f"),
            "critic's best = a best move": lambda r: num(r["top1_share"], ".0%"),
            "regret: critic's best (dB²)": lambda r: num(r["regret_critic_db2"], ".3f"),
            "policy's move": lambda r: num(r["regret_policy_db2"], ".3f"),
            "uniform pick": lambda r: num(r["regret_uniform_db2"], ".3f"),
            "policy = critic's best": lambda r: num(r["policy_is_critic_best_share"], ".0%"),
            "states": lambda r: str(r["states"])}
    io.atomic_write_text(dest.with_suffix(".md"), "\n".join([
        "# Critic probe: does the critic rank a UAV's moves as the truth one slot ahead does?", "",
        f"Generated by `python -m studies.critic_ranking.critic_probe` "
        f"(profile `{params['profile']}`): each policy flown on the first "
        f"{len(maps)} test episodes under its training reward; at every slot and for every UAV, all "
        f"{len(local_moves(params['planning']['max_move']))} moves of that UAV (the others flying the policy's "
        "moves) scored by the next slot's error E_{t+1} (dB²) and by the first critic's Q_i. 'rank corr.' is the "
        "Spearman correlation of Q with −E_{t+1} over the moves, averaged over the (slot, UAV, episode) states; a "
        "regret is E_{t+1} of a pick minus that of the best move, averaged over the states. The critic values the "
        "rest of the episode too, so a good critic need not agree everywhere with the one-step truth.", "",
        *md_table(rows, cols), ""]))


if __name__ == "__main__":
    main()
