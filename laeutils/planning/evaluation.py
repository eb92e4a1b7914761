"""What notebooks 06 and 08 compute: the heuristics and the ground-truth yardsticks on the test episodes (06), the
learned planners' runs gathered over seeds beside them (08), as rows and metrics (laeutils.reporting.planning
writes them as text).

Every cumulative MSE is Σ_t E_t over the n_T slots (dB²), the mean over the test episodes and repeats.
"""
from __future__ import annotations

import copy
import csv
import functools
from pathlib import Path

import numpy as np

from laeutils.core.names import PLANNERS
from laeutils.core.params import run_episodes
from laeutils.planning.cache import maps_fingerprint, spec_for
from laeutils.planning.planners import GreedyInformative, Lawnmower, RandomMoves, StaticOnly, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.yardsticks import (
    OneStepOracle,
    OpenLoop,
    PresentFieldOracle,
    placement_floor,
    room_share,
    search_open_loop,
)

YARDSTICKS = ("oracle", "present_oracle", "open_loop")  # not heuristics a UAV could fly: the oracles see the truth,
# the open loop is searched


def with_planning(params: dict, **overrides) -> dict:
    """`params` with some `planning` values replaced (a formation, a reward reconstructor, ...)."""
    out = copy.deepcopy(params)
    out["planning"].update(overrides)
    return out


def floor_of(params: dict, env, episodes, progress: bool = True) -> dict:
    """The placement floor with the `planning` section's search settings."""
    pl = params["planning"]
    return placement_floor(env, episodes, pl["floor_candidate_step"], pl["floor_refine_radius"],
                           pl["floor_refine_sweeps"], progress)


def floor_search(fl: dict) -> str:
    """The floor's search in words: "candidates every 16 cells + start cells, refined ±2 cells × 3 sweeps"."""
    refined = (f", refined ±{fl['refine_radius']} cells × {fl['refine_sweeps']} sweeps"
               if fl.get("refine_radius") and fl.get("refine_sweeps") else "")
    return f"candidates every {fl['candidate_step']} cells + start cells{refined}"


def heuristics() -> list:
    """The heuristic planners, in table order."""
    return [RandomMoves(), Lawnmower(), GreedyInformative(), StaticOnly()]


KEPT = ("per_slot_mse", "cumulative_mse", "cumulative_mse_mean", "cumulative_mse_std")  # of evaluate_planner's dict


def cached(cache, params: dict, data, maps: np.ndarray, kind: str, what: str, compute, **extra) -> dict:
    """compute() -> a dict of arrays and numbers, through `cache` (laeutils.planning.cache.Cache; None: computed)
    under the spec of (params, the reward `kind`, `maps`, `what`, extra); arrays come back as arrays."""
    if cache is None:
        return compute()
    spec = spec_for(params, data, maps, kind, what, __name__, result="per_episode", **extra)
    out = cache.get(spec, lambda: {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in compute().items()})
    return {k: np.asarray(v) if isinstance(v, list) else v for k, v in out.items()}


def evaluate_heuristics(params: dict, maps: np.ndarray, data, formations: dict, kinds, oracle_kinds,
                        progress: bool = True, train_maps: np.ndarray | None = None, cache=None,
                        main_start: str | None = None) -> dict:
    """{(formation, reward, slug): evaluate_planner dict (its KEPT keys) and "name"} for the heuristics under every
    reward in `kinds` and the one-step oracle under `oracle_kinds`, from each named start, and from the main start
    (`main_start`, by default the first of `formations`: the pool evaluates one start per job) also the
    present-field oracle. Only Random draws random numbers: the others (lawnmower, greedy, static, the oracles)
    are deterministic and run once (std 0).
    train_maps: also the open-loop yardstick under `oracle_kinds` from the main start (its moves searched on the
    first planning.open_loop_episodes training episodes; 0 = none). cache: each result through it (`cached`)."""
    pl, out = params["planning"], {}
    main_start = next(iter(formations)) if main_start is None else main_start
    episodes = np.arange(len(maps))
    for setting, spec in formations.items():
        main = setting == main_start
        for kind in kinds:
            p = with_planning(params, init_positions=spec, reward_reconstructor=kind)
            env = functools.cache(lambda p=p, kind=kind: make_env(p, maps, kind, data))  # only where computed
            planners = heuristics() + ([OneStepOracle()] + ([PresentFieldOracle()] if main else [])
                                       if kind in oracle_kinds else [])
            for planner in planners:
                repeats = pl["repeats"] if isinstance(planner, RandomMoves) else 1

                def compute(planner=planner, repeats=repeats, env=env):
                    res = evaluate_planner(planner, env(), episodes, repeats, pl["seed"], progress)
                    return {k: res[k] for k in KEPT}

                out[(setting, kind, planner.slug)] = {**cached(cache, p, data, maps, kind, planner.slug, compute,
                                                               repeats=repeats, seed=pl["seed"]), "name": planner.name}
            if train_maps is not None and main and kind in oracle_kinds and pl["open_loop_episodes"] > 0:
                search = np.arange(min(pl["open_loop_episodes"], len(train_maps)))

                def compute(p=p, kind=kind, env=env, search=search):
                    moves = search_open_loop(make_env(p, train_maps, kind, data), search, progress)
                    res = evaluate_planner(OpenLoop(moves), env(), episodes, 1, pl["seed"], progress)
                    return {**{k: res[k] for k in KEPT}, "moves": moves}

                res = cached(cache, p, data, maps, kind, OpenLoop.slug, compute, seed=pl["seed"],
                             search_maps=maps_fingerprint(train_maps[search]))
                out[(setting, kind, OpenLoop.slug)] = {**res, "name": OpenLoop.name}
    return out


def placement_floors(params: dict, maps: np.ndarray, data, kinds, progress: bool = True, cache=None) -> dict:
    """{reward: placement_floor dict (without the placements)} on the test episodes (footprints anywhere:
    independent of the start). cache: each result through it (`cached`)."""
    out = {}
    for kind in kinds:
        p = with_planning(params, reward_reconstructor=kind)

        def compute(p=p, kind=kind):
            fl = floor_of(params, make_env(p, maps, kind, data), np.arange(len(maps)), progress)
            return {k: v for k, v in fl.items() if k != "placements"}

        out[kind] = cached(cache, p, data, maps, kind, "floor", compute)
    return out


def heuristic_rows(results: dict, floors: dict) -> list[dict]:
    """Table rows: start, reward, planner, cumulative MSE, std over repeats, first and last slot, room captured."""
    rows = []
    for (setting, kind, slug), res in results.items():
        rnd, floor = results[(setting, kind, "random")]["cumulative_mse_mean"], floors.get(kind)
        rows.append({"start": setting, "reward_reconstructor": kind, "planner": res["name"],
                     "cumulative_mse_db2": res["cumulative_mse_mean"], "std_over_repeats": res["cumulative_mse_std"],
                     "first_slot_mse_db2": float(res["per_slot_mse"][:, :, 0].mean()),
                     "last_slot_mse_db2": float(res["per_slot_mse"][:, :, -1].mean()),
                     "room_captured": room_share(rnd, res["cumulative_mse_mean"], floor["cumulative_mse_mean"])
                     if floor else None})
    for kind, fl in floors.items():
        rows.append({"start": "anywhere", "reward_reconstructor": kind,
                     "planner": f"Placement floor (ground truth, {floor_search(fl)})",
                     "cumulative_mse_db2": fl["cumulative_mse_mean"], "std_over_repeats": 0.0,
                     "first_slot_mse_db2": float(fl["per_slot_mse"][:, 0].mean()),
                     "last_slot_mse_db2": float(fl["per_slot_mse"][:, -1].mean()), "room_captured": 1.0})
    return rows


def heuristic_metrics(results: dict, floors: dict) -> dict:
    """{start: {reward: {slug: {cumulative_mse_db2, std}}}, "floor": {reward: {cumulative_mse_db2, candidate_step}}}."""
    out: dict = {}
    for (setting, kind, slug), res in results.items():
        out.setdefault(setting, {}).setdefault(kind, {})[slug] = {"cumulative_mse_db2": res["cumulative_mse_mean"],
                                                                  "std": res["cumulative_mse_std"]}
    out["floor"] = {kind: {"cumulative_mse_db2": fl["cumulative_mse_mean"], "candidate_step": fl["candidate_step"]}
                    for kind, fl in floors.items()}
    return out


# --- notebook 08: the learned planners beside the heuristics ----------------------------------------
def learned_by_planner(run_metrics: dict, n_uavs: int, static_spacing, episodes: int) -> dict:
    """Runs of one configuration (UAVs, static spacing, training episodes) grouped by (planner slug, training reward):
    {(slug, train_reward): {"name", "runs": [names], "test": {reward: [cumulative MSE per seed]}, "train_s": [...]}}."""
    out: dict = {}
    for name, m in run_metrics.items():
        r = m["run"]
        if r["n_uavs"] != n_uavs or r["static_spacing"] != static_spacing or m["training"]["episodes"] != episodes:
            continue
        g = out.setdefault((r["planner"], r["reward"]), {"name": r["planner_name"], "runs": [], "test": {}, "train_s": []})
        g["runs"].append(name)
        g["train_s"].append(m["training"]["train_s"])
        for kind, t in m["test"].items():
            g["test"].setdefault(kind, []).append(t["cumulative_mse_db2"])
    return out


def runs_of(params: dict, planner: str, reward: str, n_uavs: int, static_spacing, episodes: int) -> list[str]:
    """Names of the `planner_runs` entries of one planner, training reward and configuration, in params order."""
    return [name for name, r in params["planner_runs"].items()
            if r["planner"] == planner and r["reward"] == reward and r["n_uavs"] == n_uavs
            and r["static_spacing"] == static_spacing and run_episodes(params, r) == episodes]


def mean_std(v) -> tuple[float, float]:
    v = np.asarray(v, float)
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0


def comparison_rows(learned: dict, heur: dict, start: str, kinds) -> list[dict]:
    """One row per planner (learned: mean ± std over seeds; heuristics: ± over repeats) with the cumulative MSE and
    the share of the room to the placement floor under each reward reconstructor."""
    rows = []
    for (slug, train_kind), g in learned.items():
        row = {"planner": f"{g['name']} (trained on {train_kind})", "seeds": len(g["runs"])}
        for kind in kinds:
            mean, std = mean_std(g["test"][kind])
            row[f"{kind}_db2"], row[f"{kind}_std"] = mean, std
            row[f"{kind}_room"] = room_share(heur[start][kind]["random"]["cumulative_mse_db2"], mean,
                                                heur["floor"][kind]["cumulative_mse_db2"])
        rows.append(row)
    names = {s: PLANNERS[s] for s in ("random", "lawnmower", "greedy", "static", "oracle", "present_oracle", "open_loop")}
    for slug, label in names.items():
        if slug in YARDSTICKS and not any(slug in heur[start][kind] for kind in kinds):
            continue  # a yardstick this run did not compute (open_loop_episodes 0)
        row = {"planner": label, "seeds": 0}
        for kind in kinds:
            h = heur[start][kind].get(slug, {})
            mean = h.get("cumulative_mse_db2")
            row[f"{kind}_db2"], row[f"{kind}_std"] = mean, h.get("std")
            row[f"{kind}_room"] = room_share(heur[start][kind]["random"]["cumulative_mse_db2"], mean,
                                        heur["floor"][kind]["cumulative_mse_db2"])
        rows.append(row)
    row = {"planner": "Placement floor (ground truth)", "seeds": 0}
    for kind in kinds:
        row[f"{kind}_db2"], row[f"{kind}_std"], row[f"{kind}_room"] = heur["floor"][kind]["cumulative_mse_db2"], 0.0, 1.0
    rows.append(row)
    return rows


def _key(slug: str, train_kind: str) -> str:
    """Metric key of a learned planner: its slug, with the training reward appended unless it is stage1."""
    return slug if train_kind == "stage1" else f"{slug}_{train_kind}"


def planning_metrics(learned: dict, heur: dict, start: str, kinds) -> dict:
    """results/metrics/planning.json: {reward: {planner: {cumulative_mse_db2, std, room_captured[, seeds]}}, "training": ...}
    with short keys (madp, cnn_attention, cnn, madp_tuned = MADP trained on the tuned reward, random, ..., oracle, floor)."""
    out: dict = {}
    for kind in kinds:
        rnd, floor = heur[start][kind]["random"]["cumulative_mse_db2"], heur["floor"][kind]["cumulative_mse_db2"]
        d = {}
        for (slug, train), g in learned.items():
            mean, std = mean_std(g["test"][kind])
            d[_key(slug, train)] = {"cumulative_mse_db2": mean, "std": std, "seeds": len(g["runs"]),
                                    "room_captured": room_share(rnd, mean, floor)}
        for slug, h in heur[start][kind].items():
            d[slug] = {"cumulative_mse_db2": h["cumulative_mse_db2"], "std": h["std"],
                       "room_captured": room_share(rnd, h["cumulative_mse_db2"], floor)}
        d["floor"] = {"cumulative_mse_db2": floor, "std": 0.0, "room_captured": 1.0}
        out[kind] = d
    out["training"] = {_key(slug, train): {"train_s": float(np.mean(g["train_s"])), "seeds": len(g["runs"])}
                       for (slug, train), g in learned.items()}
    return out


def training_curves(learned: dict, planners_dir, train_kind: str = "stage1") -> dict:
    """{planner name: [one learning curve (list of rows) per seed]} from results/planners/<run>/curve.csv."""
    return {g["name"]: [read_curve(Path(planners_dir) / name / "curve.csv") for name in g["runs"]]
            for (slug, train), g in learned.items() if train == train_kind}


def read_curve(path) -> list[dict]:
    """One run's learning curve (results/planners/<run>/curve.csv) as rows of floats (empty cells left out)."""
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items() if v not in ("", "None")} for row in csv.DictReader(f)]
