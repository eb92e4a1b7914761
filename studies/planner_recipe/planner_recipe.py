"""Does the trainer learn? Short runs of the learned planners beside the heuristics (issue 24).

    .venv/bin/python -m studies.planner_recipe.planner_recipe [--reward tps] [--episodes 400] [--seeds 0 1]
        [--planners madp cnn] [--without twin_critics ...] [--set bc_weight=1.0 ...] [--test-episodes 10] [--threads 1]

Trains each planner (planning section's main setting; `planner_training` with `--episodes`) on the training
split under one reward, then scores it on the first test episodes beside Random and Static UAVs, and reports
the diagnostics of its last iterations (saturation, state dependence). `--without K ...` adds one run per
named change with that change undone (twin_critics, policy_delay, target_noise, max_grad_norm,
pretanh_penalty, reward_baseline, position_inputs, actor_starts, explore_sigma_min): what each buys.
`--critic spatial` trains with the critic that draws the post-move positions onto its map
(studies/planner_recipe/spatial_critic.py) in place of the MLP critic. `--set critic=glimpse [actor_glimpse=true]` trains with
the glimpse critic (and the actor's local view) of laeutils/planning/glimpse.py.

Needs data/dataset (and the reward's checkpoint for stage1 / tuned). Writes
studies/planner_recipe/results/planner_recipe_<reward>.json (each run's final diagnostics and test cumulative MSE, dB²). With
`--without`, or with `--report` alone (no training), it also writes the table of what each change buys, mean ± std
over the seeds in the file: studies/planner_recipe/results/planner_recipe_<reward>_<planner>_e<episodes>.md
(studies/planner_recipe/recipe.py).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np
import yaml

from laeutils.core import io
from laeutils.core import params as P
from laeutils.core.paths import project_root
from laeutils.pipeline import runtime
from laeutils.planning.diagnostics import collapse_flags
from laeutils.planning.planners import RandomMoves, StaticOnly, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.runs import PLANNERS, config_for
from laeutils.planning.trainer import LearnedPlanner, Trainer
from laeutils.planning.yardsticks import OneStepOracle, OpenLoop, search_open_loop
from laeutils.world import dataset as D
from studies.critic_ranking.critic_probe import Scoring
from studies.critic_ranking.probe import move_agreement
from studies.planner_recipe.recipe import CHANGES, render_leave_one_out
from studies.planner_recipe.spatial_critic import use_spatial_critic

UNDO = {"twin_critics": False, "policy_delay": 1, "target_noise": 0.0, "max_grad_norm": 0.0, "pretanh_penalty": 0.0,
        "reward_baseline": "none", "position_inputs": False, "actor_starts": 0, "explore_sigma_min": 0.02}
if set(UNDO) != set(CHANGES):  # the report describes every change a run can undo
    raise RuntimeError(f"UNDO {sorted(UNDO)} and studies/planner_recipe/recipe.py.CHANGES {sorted(CHANGES)} differ")


def save(path, out: dict) -> None:
    """Write `out`, keeping the runs another process wrote to the file meanwhile (runs in parallel share it)."""
    if path.is_file():  # in place: the caller keeps adding to the same dict
        for key, run in io.load_json(path).get("runs", {}).items():
            out.setdefault("runs", {}).setdefault(key, run)
    io.save_json(path, out)


def main(argv=None):
    params = P.load()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reward", default="tps")
    ap.add_argument("--episodes", type=int, default=400)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--planners", nargs="+", default=["madp", "cnn"], choices=list(PLANNERS))
    ap.add_argument("--without", nargs="*", default=[], choices=list(UNDO))
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                    help="planner_training overrides of every run (e.g. bc_weight=1.0), recorded in the run's key")
    ap.add_argument("--critic", default="mlp", choices=["mlp", "spatial"],
                    help="spatial: the post-move positions drawn onto the critic's map (spatial_critic.py)")
    ap.add_argument("--probe", action="store_true",
                    help="also score the trained critic's ranking of each UAV's moves on the test episodes (critic_probe.py)")
    ap.add_argument("--test-episodes", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--open-loop-episodes", type=int, default=16, help="training episodes the open loop is searched on")
    ap.add_argument("--report", action="store_true", help="only write the leave-one-out tables from the file")
    args = ap.parse_args(argv)
    if args.report:
        return report(args.reward, args.planners, args.episodes)
    runtime.configure(args.threads, seed=0)
    overrides = {k: yaml.safe_load(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    root = project_root()
    data = root / "data"
    pl = params["planning"]
    train = np.asarray(D.load_split(data / "dataset", "train", params).maps)
    test = np.asarray(D.load_split(data / "dataset", "test", params).maps)[: args.test_episodes]
    out_path = root / "studies" / "planner_recipe" / "results" / f"planner_recipe_{args.reward}.json"
    out = io.load_json(out_path) if out_path.is_file() else {}
    out.update(profile=params["profile"], reward=args.reward, threads=args.threads, test_episodes=len(test),
               setting={k: pl[k] for k in ("n_uavs", "static_spacing", "init_positions", "max_move")},
               reward_r_patch=pl["reward_r_patch"])
    test_env = make_env(params, test, args.reward, data)
    eps = np.arange(len(test))
    if "open_loop" not in out.get("heuristics", {}):  # deterministic given the reward and the data: once per file
        open_loop = search_open_loop(make_env(params, train, args.reward, data), np.arange(args.open_loop_episodes))
        out["heuristics"] = {
            "random": evaluate_planner(RandomMoves(), test_env, eps, pl["repeats"], pl["seed"], False)["cumulative_mse_mean"],
            "static": evaluate_planner(StaticOnly(), test_env, eps, 1, pl["seed"], False)["cumulative_mse_mean"],
            "open_loop": evaluate_planner(OpenLoop(open_loop), test_env, eps, 1, pl["seed"], False)["cumulative_mse_mean"],
            "oracle": evaluate_planner(OneStepOracle(), test_env, eps, 1, pl["seed"], False)["cumulative_mse_mean"],
            "open_loop_episodes": args.open_loop_episodes}
        io.save_json(out_path, out)
    runs = out.setdefault("runs", {})
    tag = "".join(f"/{k}={v}" for k, v in overrides.items()) + ("/critic=spatial" if args.critic == "spatial" else "")
    for planner in args.planners:
        for variant in ["recipe", *[f"without_{k}" for k in args.without]]:
            for seed in args.seeds:
                key = f"{planner}/{variant}{tag}/episodes_{args.episodes}/s{seed}"
                if key in runs and not (args.probe and "critic_probe" not in runs[key]):
                    continue  # measured already (delete it from the file to measure again)
                cfg = config_for(params, {"planner": planner, "reward": args.reward, "seed": seed,
                                          "episodes": args.episodes, "static_spacing": pl["static_spacing"],
                                          "n_uavs": pl["n_uavs"]})
                cfg = dataclasses.replace(cfg, **overrides)
                if variant != "recipe":
                    undone = variant.removeprefix("without_")
                    cfg = dataclasses.replace(cfg, **{undone: UNDO[undone]})
                env = make_env(params, train, args.reward, data)
                t0 = time.perf_counter()
                tr = Trainer(env, np.arange(len(train)), cfg)
                if args.critic == "spatial":
                    use_spatial_critic(tr.agent, env.shape, env.max_move, env.uav_fp)
                tr = tr.train(progress=True, desc=f"{planner} {variant} s{seed}")
                res = evaluate_planner(LearnedPlanner(tr.agent, planner, planner), test_env, eps, pl["repeats"],
                                       pl["seed"], False)
                last = tr.log[-5:]
                diag = {k: float(np.mean([r[k] for r in last])) for k in last[-1] if k.startswith("diagnostics/")}
                traj = res["trajectories"][0]  # [E, n_T, M, 2]: the first repeat
                moves = np.diff(traj, axis=1)
                runs[key] = {
                    "test_cumulative_mse_db2": res["cumulative_mse_mean"], "test_std_over_repeats": res["cumulative_mse_std"],
                    "test_move_std_across_episodes": float(moves.std(axis=0).mean()),
                    "test_distinct_trajectories": len({t.tobytes() for t in traj}),
                    "train_min": (time.perf_counter() - t0) / 60, "final_diagnostics": diag,
                    "final_flags": collapse_flags(tr.log[-1]),
                    "curve": [{k: r.get(k) for k in ("episodes", "charts/cumulative_mse_db2",
                                                     "charts/static_cumulative_mse_db2", "diagnostics/saturated_share",
                                                     "diagnostics/action_std_mean", "losses/td_rms")} for r in tr.log]}
                if args.probe:  # the critic probe on the test episodes (studies/critic_ranking/critic_probe.py)
                    scoring = Scoring(LearnedPlanner(tr.agent, planner, planner))
                    evaluate_planner(scoring, test_env, eps, 1, pl["seed"], False)
                    runs[key]["critic_probe"] = move_agreement(*scoring.collected()[:3])
                save(out_path, out)
                r = runs[key]
                print(json.dumps({k: v for k, v in r.items() if k != "curve"}, indent=1), out["heuristics"])
    if args.without:
        report(args.reward, args.planners, args.episodes)


def report(reward: str, planners, episodes: int) -> None:
    """The leave-one-out table per planner from planner_recipe_<reward>.json (every seed in the file)."""
    bench = project_root() / "studies" / "planner_recipe" / "results"
    out = io.load_json(bench / f"planner_recipe_{reward}.json")
    for planner in planners:
        path = bench / f"planner_recipe_{reward}_{planner}_e{episodes}.md"
        io.atomic_write_text(path, render_leave_one_out(out, planner, episodes))
        print(f"wrote {path.relative_to(project_root())}")


if __name__ == "__main__":
    main()
