"""Where planning matters (notebook 09, no training) and MADP's ablations over the static spacing and the
number of UAVs (notebook 10, Figs. ex2_2 / ex2_3).

Every cumulative MSE is Σ_t E_t over the n_T slots (dB²), the mean over the first `test_episodes` test
episodes and the repeats (Random and the learned planners; the deterministic ones run once, std 0).
"room" = Random − placement floor: what any planner could gain over random moves; a planner's share of
it is (Random − planner) / room.

    settings(params)                the settings of `planning_settings`, one varied at a time around `planning`
    ablation_configs(params)        the spacing sweep and the UAV sweep, each configuration with its runs
    evaluate(...)                   one planner or yardstick, one reward, one environment: through the cache of
                                    laeutils.planning.cache (a rerun after a figure edit, an interrupted notebook or
                                    a fresh clone with the shipped results costs seconds, not the oracle's hours)
    *_rows / *_metrics              table rows, results/{studies/,}metrics/*.json (laeutils.reporting.planning writes
                                    the claims and the Markdown)
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from laeutils.core.params import ABLATION_YARDSTICKS, run_episodes
from laeutils.core.paths import input_dir
from laeutils.planning.cache import Cache, file_digest, spec_for
from laeutils.planning.evaluation import floor_of, read_curve, with_planning
from laeutils.planning.planners import GreedyInformative, RandomMoves, StaticOnly, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.runs import load_policy
from laeutils.planning.yardsticks import OneStepOracle, room_share_reported

SLUGS = ABLATION_YARDSTICKS  # every heuristic and yardstick notebook 10 can set beside MADP (ablations.yardsticks)
AXES = (("init_positions", "formations", "start"), ("max_move", "max_moves", "max move (cells)"),
        ("uav_footprint", "uav_footprints", "UAV footprint (cells)"))


# --- what is evaluated --------------------------------------------------------------------------
def test_subset(maps: np.ndarray, n: int | None) -> np.ndarray:
    """The first n test episodes (all when n is None)."""
    if n is not None and n > len(maps):
        raise ValueError(f"test_episodes={n} but the test split has {len(maps)} episodes")
    return maps if n is None else maps[:n]


def settings(params: dict) -> dict:
    """{name: {"overrides": planning overrides, "axis", "value"}}: "main" (the `planning` section) first, then each
    value of `planning_settings` that differs from it, one setting varied at a time."""
    pl, ps = params["planning"], params["planning_settings"]
    out = {"main": {"overrides": {}, "axis": None, "value": None}}
    for key, list_key, _ in AXES:
        for v in ps[list_key]:
            if v != pl[key]:
                out[f"{key}={v}"] = {"overrides": {key: v}, "axis": key, "value": v}
    return out


def ablation_configs(params: dict) -> dict:
    """{"spacing": [(static_spacing, n_uavs, [runs])], "uavs": [...]}: the `planner_runs` entries of
    ablations.planner / reward / episodes, the spacing sweep at spacing_sweep_uavs UAVs (denser first, none last),
    the UAV sweep at uav_sweep_spacing (fewer UAVs first). A sweep with no runs is an error naming what to add."""
    ab = params["ablations"]
    episodes = ab["episodes"] or params["planner_training"]["episodes"]
    runs = {name: r for name, r in params["planner_runs"].items()
            if r["planner"] == ab["planner"] and r["reward"] == ab["reward"] and run_episodes(params, r) == episodes}
    by_config: dict = {}
    for name, r in runs.items():
        by_config.setdefault((r["static_spacing"], r["n_uavs"]), []).append(name)
    spacing = sorted(((s, m, n) for (s, m), n in by_config.items() if m == ab["spacing_sweep_uavs"]),
                     key=lambda c: (c[0] is None, c[0] or 0))
    uavs = sorted(((s, m, n) for (s, m), n in by_config.items() if s == ab["uav_sweep_spacing"]), key=lambda c: c[1])
    for sweep, found in (("spacing", spacing), ("uavs", uavs)):
        if len(found) < 2:
            raise ValueError(f"the {sweep} sweep needs planner_runs entries of planner {ab['planner']!r}, reward "
                             f"{ab['reward']!r} and {episodes} episodes in at least two configurations; found {found}")
    return {"spacing": spacing, "uavs": uavs}


def _summary(res: dict) -> dict:
    return {"cumulative_mse_db2": res["cumulative_mse_mean"], "std": res["cumulative_mse_std"],
            "per_slot_mse_db2": np.asarray(res["per_slot_mse"]).mean(
                axis=tuple(range(np.ndim(res["per_slot_mse"]) - 1))).tolist()}


def evaluate(params: dict, maps: np.ndarray, data: Path, kind: str, what: str, cache: Cache,
             oracle_moves_per_axis: int | None = None, policy: Path | None = None, progress: bool = True) -> dict:
    """{cumulative_mse_db2, std, per_slot_mse_db2} of `what` ("random", "greedy", "static", "oracle", "floor" or
    "policy" with `policy` = a saved planner) under the `kind` reward in the environment of params["planning"]."""
    pl = params["planning"]
    extra = {"repeats": pl["repeats"], "seed": pl["seed"]}
    if what == "oracle":  # a lattice as large as the move set is every move: one spec for both
        k = oracle_moves_per_axis
        oracle_moves_per_axis = None if k is None or k >= 2 * pl["max_move"] + 1 else k
        extra["moves_per_axis"] = oracle_moves_per_axis
    if what == "floor":  # independent of the move limit and the repeats (the start cells are candidates)
        extra = {}
    if what == "policy":
        extra["policy"] = file_digest(policy)
    spec = spec_for(params, data, maps, kind, what, __name__, **extra)

    def compute():
        env = make_env(with_planning(params, reward_reconstructor=kind), maps, kind, data)
        episodes = np.arange(len(maps))
        if what == "floor":
            fl = floor_of(params, env, episodes, progress)
            return {"cumulative_mse_db2": fl["cumulative_mse_mean"], "std": 0.0,
                    "per_slot_mse_db2": fl["per_slot_mse"].mean(axis=0).tolist()}
        if what == "policy":
            planner = load_policy(policy)
        else:
            planner = {"random": RandomMoves(), "greedy": GreedyInformative(), "static": StaticOnly(),
                       "oracle": OneStepOracle(oracle_moves_per_axis)}[what]
        repeats = pl["repeats"] if what in ("random", "policy") else 1
        return _summary(evaluate_planner(planner, env, episodes, repeats, pl["seed"], progress))

    return cache.get(spec, compute)


# --- notebook 09: where planning matters ----------------------------------------------------------
def evaluate_settings(params: dict, maps: np.ndarray, data: Path, kinds, cache: Cache, progress: bool = True) -> dict:
    """{setting: {reward: {slug: result}}} for Random, Greedy, the one-step oracle and the placement floor."""
    k = params["planning_settings"]["oracle_moves_per_axis"]
    out: dict = {}
    for name, s in settings(params).items():
        p = with_planning(params, **s["overrides"])
        for kind in kinds:
            out.setdefault(name, {})[kind] = {
                slug: evaluate(p, maps, data, kind, slug, cache, oracle_moves_per_axis=k, progress=progress)
                for slug in ("random", "greedy", "oracle", "floor")}
    return out


def _share(res: dict, slug: str) -> float | None:
    return room_share_reported(res["random"]["cumulative_mse_db2"], res[slug]["cumulative_mse_db2"],
                               res["floor"]["cumulative_mse_db2"])


def settings_rows(params: dict, results: dict) -> list[dict]:
    """One row per (axis, value, reward); the main setting appears once per axis (as that axis's own value)."""
    pl, rows = params["planning"], []
    spec = settings(params)
    for key, _, label in AXES:
        names = ["main"] + [n for n, s in spec.items() if s["axis"] == key]
        values = [pl[key]] + [spec[n]["value"] for n in names[1:]]
        for name, value in sorted(zip(names, values), key=lambda nv: str(nv[1]) if key == "init_positions" else nv[1]):
            for kind, res in results[name].items():
                rnd, fl = res["random"]["cumulative_mse_db2"], res["floor"]["cumulative_mse_db2"]
                rows.append({"varied": label, "value": value, "main": name == "main", "reward_reconstructor": kind,
                             "random_db2": rnd, "random_std": res["random"]["std"],
                             "greedy_db2": res["greedy"]["cumulative_mse_db2"],
                             "oracle_db2": res["oracle"]["cumulative_mse_db2"], "floor_db2": fl, "room_db2": rnd - fl,
                             "room_share_of_random": (rnd - fl) / rnd, "greedy_share": _share(res, "greedy"),
                             "oracle_share": _share(res, "oracle"), "random_over_floor": rnd / fl})
    return rows


def settings_metrics(results: dict) -> dict:
    """results/studies/metrics/planning_settings.json: {setting: {reward: {slug: {cumulative_mse_db2, std}}, room...}}."""
    out: dict = {}
    for name, by_kind in results.items():
        for kind, res in by_kind.items():
            d = {slug: {"cumulative_mse_db2": r["cumulative_mse_db2"], "std": r["std"]} for slug, r in res.items()}
            d["room_db2"] = res["random"]["cumulative_mse_db2"] - res["floor"]["cumulative_mse_db2"]
            d["oracle_share"] = _share(res, "oracle")
            out.setdefault(name, {})[kind] = d
    return out


# --- notebook 10: the ablations -----------------------------------------------------------------------
def evaluate_config(params: dict, maps: np.ndarray, data: Path, spacing, n_uavs: int, runs, kinds, cache: Cache,
                    progress: bool = True) -> dict:
    """{reward: {"madp": [result per run], slug: result}} in the configuration (static spacing, UAV count), a slug
    per entry of ablations.yardsticks."""
    p = with_planning(params, static_spacing=spacing, n_uavs=n_uavs)
    out: dict = {}
    for kind in kinds:
        d = {"madp": [evaluate(p, maps, data, kind, "policy", cache, policy=input_dir(Path(data), f"planners/{run}")
                               / "policy.pt", progress=progress) for run in runs]}
        for slug in params["ablations"]["yardsticks"]:
            d[slug] = evaluate(p, maps, data, kind, slug, cache, progress=progress)
        out[kind] = d
    return out


def label(sweep: str, spacing, n_uavs) -> str:
    return ("none" if spacing is None else str(spacing)) if sweep == "spacing" else str(n_uavs)


def ablation_rows(configs: dict, results: dict, reported: dict) -> list[dict]:
    """One row per (sweep, configuration, reward): MADP mean ± std over seeds beside the heuristics and yardsticks
    (None for a slug that was not evaluated; MADP's room share needs the floor)."""
    paper = {"spacing": reported["fig_ex2_2_static_spacing"], "uavs": reported["fig_ex2_3_uav_count"]}
    rows = []
    for sweep, found in configs.items():
        for spacing, n_uavs, runs in found:
            value = label(sweep, spacing, n_uavs)
            for kind, res in results[(spacing, n_uavs)].items():
                madp = [r["cumulative_mse_db2"] for r in res["madp"]]
                row = {"sweep": sweep, "value": value, "static_spacing": spacing, "n_uavs": n_uavs,
                       "reward_reconstructor": kind, "seeds": len(madp), "madp_db2": float(np.mean(madp)),
                       "madp_std": float(np.std(madp, ddof=1)) if len(madp) > 1 else 0.0}
                row.update({f"{slug}_db2": res[slug]["cumulative_mse_db2"] if slug in res else None for slug in SLUGS})
                row["madp_room"] = None if row["floor_db2"] is None else \
                    room_share_reported(row["random_db2"], row["madp_db2"], row["floor_db2"])
                pv = paper[sweep].get(int(value) if value != "none" else "none")
                row["paper_madp_db2"] = pv if kind == "stage1" else None
                rows.append(row)
    return rows


def ablation_metrics(rows: list[dict], params: dict) -> dict:
    """results/metrics/ablations.json: {sweep: {value: {reward: {madp, madp_std, seeds, random, ...}}}}, the
    yardsticks of ablations.yardsticks (madp_room: None without the floor)."""
    out: dict = {"test_episodes": params["ablations"]["test_episodes"], "yardsticks": params["ablations"]["yardsticks"],
                 "episodes": params["ablations"]["episodes"] or params["planner_training"]["episodes"]}
    for r in rows:
        d = {"madp": r["madp_db2"], "madp_std": r["madp_std"], "seeds": r["seeds"], "madp_room": r["madp_room"],
             **{slug: r[f"{slug}_db2"] for slug in SLUGS if r[f"{slug}_db2"] is not None}}
        out.setdefault(r["sweep"], {}).setdefault(r["value"], {})[r["reward_reconstructor"]] = d
    return out


def curves_of(planners_dir: Path, configs: list) -> dict:
    """{configuration label: [learning curve rows per seed]} from results/planners/<run>/curve.csv."""
    return {label: [read_curve(Path(planners_dir) / run / "curve.csv") for run in runs] for label, runs in configs}
