"""The pipeline's long computations as independent jobs, so that `laeutils.pool` runs them two at a time
(DVC runs its stages one after another, and one of these gains little from a second thread).

Each job writes where its stage looks first: a trained checkpoint or policy into data/<folder>/, a yardstick's
or an evaluation's result into its cache (laeutils.planning.cache). The stage then adopts or reads it in
seconds, and computes itself whatever no job did, so a job list that misses something costs time, never a
wrong number.

    reconstructor_jobs / planner_jobs / planning_jobs / ablation_jobs(params)   the jobs of each stage
    settings_jobs / scaling_jobs(params)  the studies' (notebooks 09 and 11, `make studies`)
    run(params, job, data, results)       compute one job (in a worker process: threads already set)

A job is a tuple: ("reconstructor", section), ("planner", run), ("planning", start, reward),
("floor", reward), ("ablation", static spacing, UAVs, reward, slug), ("setting", name, reward, slug),
("scaling", width D, budget E epochs); `cost` is its rough length (min on one
core of the cpu profile, from results/timings/ and the caches' compute times), only to start the longest first.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from laeutils.params import run_episodes
from laeutils.paths import input_dir
from laeutils.planning.protocol import planning_rewards, planning_starts, yardstick_rewards

RECONSTRUCTORS = ("recmae", "ae", "recmae_tps")  # notebooks 03 and 04's trainings (their params sections)
KINDS = ("reconstructor", "planner", "planning", "floor", "ablation", "setting", "scaling", "long_run")
SETTINGS_REWARDS = ("stage1", "tuned", "tps")  # notebook 09's reward reconstructors (the notebook reads it here)
SETTINGS_SLUGS = ("random", "greedy", "oracle", "floor")  # what notebook 09 evaluates per setting and reward
# (laeutils.planning.ablations.evaluate_settings; tests/test_pool.py checks that the jobs leave it nothing)


def reconstructor_jobs(params: dict) -> list[tuple]:
    return [("reconstructor", s) for s in RECONSTRUCTORS]


def planner_jobs(params: dict, names=None) -> list[tuple]:
    names = list(params["planner_runs"]) if names is None else list(names)
    unknown = [n for n in names if n not in params["planner_runs"]]
    if unknown:
        raise ValueError(f"runs {unknown} are not entries of planner_runs: {list(params['planner_runs'])}")
    return [("planner", n) for n in names]


def planning_jobs(params: dict) -> list[tuple]:
    """Notebook 06's results: the heuristics (and under the yardstick rewards the oracle, from the first start also
    the open loop) per (start, reward), and the placement floor per yardstick reward."""
    return ([("planning", s, k) for s in planning_starts(params) for k in planning_rewards(params)]
            + [("floor", k) for k in yardstick_rewards(params)])


def ablation_jobs(params: dict) -> list[tuple]:
    """Notebook 10's yardsticks and heuristics, per configuration of either sweep and reward of planning.rewards
    (its policies are evaluated by the notebook: seconds each, and only once they are trained)."""
    from laeutils.planning.ablations import ablation_configs

    configs = {(s, m) for found in ablation_configs(params).values() for s, m, _ in found}
    return [("ablation", s, m, k, slug) for s, m in sorted(configs, key=lambda c: (c[0] is None, c[0] or 0, c[1]))
            for k in yardstick_rewards(params) for slug in params["ablations"]["yardsticks"]]


def settings_jobs(params: dict) -> list[tuple]:
    """Notebook 09's results: Random, Greedy, the oracle and the floor per setting and reward reconstructor; the
    floor once per (start, footprint), which is all it depends on (two workers would otherwise compute it twice)."""
    from laeutils.planning.ablations import settings

    out, floors = [], set()
    for name, s in settings(params).items():
        pl = {**params["planning"], **s["overrides"]}
        first = (key := repr((pl["init_positions"], pl["uav_footprint"]))) not in floors
        floors.add(key)
        out += [("setting", name, k, slug) for k in SETTINGS_REWARDS for slug in SETTINGS_SLUGS
                if slug != "floor" or first]
    return out


def scaling_jobs(params: dict) -> list[tuple]:
    """Notebook 11's trainings: one RecMAE run per (width D, budget E epochs), and the long run of the recmae
    section's width (snapshots on its way) when the profile asks for one."""
    sc = params["recmae_scaling"]
    long = [("long_run", int(params["recmae"]["embed_dim"]), int(sc["long_run_epochs"]))] if sc["long_run_epochs"] else []
    return [("scaling", int(d), int(e)) for d in sc["embed_dims"] for e in sc["epochs"]] + long


def check(params: dict, job) -> None:
    """Refuse, by name, a job that is not one of this module's for `params` (an unknown kind, planner run or
    reconstructor): a pool given one fails before any worker starts, not with a bare KeyError inside one."""
    if not isinstance(job, tuple) or not job or job[0] not in KINDS:
        raise ValueError(f"job={job!r}: expected a tuple whose first item is one of {list(KINDS)}")
    if job[0] == "planner" and (len(job) != 2 or job[1] not in params["planner_runs"]):
        raise ValueError(f"job={job!r}: {job[1:]!r} is not an entry of planner_runs: {list(params['planner_runs'])}")
    if job[0] == "reconstructor" and (len(job) != 2 or job[1] not in RECONSTRUCTORS):
        raise ValueError(f"job={job!r}: expected ('reconstructor', one of {list(RECONSTRUCTORS)})")


def cost(params: dict, job: tuple) -> float:
    """Rough minutes on one core of the cpu profile (only the order matters: the longest first)."""
    n_test = params["dataset"]["test_episodes"]
    n_ab = params["ablations"]["test_episodes"] or n_test
    kind = job[0]
    if kind == "reconstructor":
        return {"recmae": 50.0, "ae": 15.0, "recmae_tps": 25.0}[job[1]] * params[job[1]]["epochs"] / 120
    if kind == "planner":
        run = params["planner_runs"][job[1]]
        return 12.0 * run_episodes(params, run) / 2000 * (0.5 + run["n_uavs"] / 8) + 1.5
    if kind == "floor":
        return 0.55 * n_test
    if kind == "planning":  # the oracle under a yardstick reward, the present-field oracle too from the first start
        first = job[1] == next(iter(planning_starts(params)))
        per = (0.35 * (2 if first else 1) if job[2] in yardstick_rewards(params) else 0.02)
        return per * n_test * params["planning"]["n_uavs"] / 4
    if kind == "ablation":
        slug, m = job[4], job[2]
        return {"floor": 0.55, "oracle": 0.28}.get(slug, 0.02) * n_ab * m / 4
    if kind == "setting":
        n = params["planning_settings"]["test_episodes"] or n_test
        return {"floor": 0.55, "oracle": 0.28}.get(job[3], 0.02) * n
    if kind in ("scaling", "long_run"):  # RecMAE's 23.6 s per epoch at D = 64 (notebook 03 on a pool worker), ∝ D
        return 0.4 * job[2] * job[1] / 64
    raise ValueError(f"job={job!r}: expected a job of {__name__} ({', '.join(KINDS)})")


def seed_of(params: dict, job: tuple) -> int:
    """The global seed the job's notebook sets before it (its stage's `seed_section`)."""
    if job[0] == "planner":
        return params["planner_runs"][job[1]]["seed"]
    if job[0] in ("scaling", "long_run"):
        return params["recmae_scaling"]["seed"]
    return params[job[1]]["seed"] if job[0] == "reconstructor" else params["planning"]["seed"]


def _test_maps(params: dict, data: Path) -> np.ndarray:
    from laeutils.world import dataset as D

    return np.asarray(D.load_split(input_dir(data, "dataset"), "test", params).maps)


def _tally(cache, extra_s: float = 0.0) -> dict:
    """What a job's cache did; from_scratch_s: the job's length without any cached result (what its results took
    when computed), as its stage counts it (runtime.finish's from_scratch_s)."""
    return {"computed": cache.misses, "computed_s": cache.computed_s, "reused": cache.misses == 0,
            "from_scratch_s": extra_s + cache.reused_s + cache.computed_s, "untimed": cache.reused_untimed}


def _state_of(ckpt: Path) -> str | None:
    """The sha256 of a training's checkpoint before its job ran (None: there was none)."""
    from laeutils.io import sha256_file

    return sha256_file(ckpt) if ckpt.is_file() else None


def _trained(ckpt: Path, before: str | None) -> dict:
    """{"computed": 1, "reused": False} when the job trained (its checkpoint changed and is not the shipped file),
    else {"computed": 0, "reused": True}: what `fresh_repro` counts as a recomputed shipped result."""
    from laeutils import shipped
    from laeutils.io import sha256_file

    trained = sha256_file(ckpt) != before and not shipped.is_copy(ckpt)
    return {"computed": int(trained), "reused": not trained}


def run(params: dict, job: tuple, data: Path, results: Path, progress: bool = False) -> dict:
    """Compute one job; -> {"job", "reused": bool, ...}. Imports here: a worker process starts light."""
    data, kind = Path(data), job[0]
    if kind == "reconstructor":
        from laeutils.checkpoint import load_checkpoint
        from laeutils.device import device_for
        from laeutils.reconstruction import seeds as S
        from laeutils.world import dataset as D

        section = job[1]
        model = next(m for m, s in S.SECTIONS.items() if s == section)
        train = D.load_split(input_dir(data, "dataset"), "train", params)
        ckpt = data / section / "checkpoint.pt"
        before = _state_of(ckpt)
        S.train(params, model, params[section]["seed"], np.asarray(train.slots), ckpt, progress=progress,
                device=device_for(params))  # adopts a finished checkpoint with these settings (data/ or shipped)
        return {"job": job, "epochs": len(load_checkpoint(ckpt)["history"]), "from_scratch_s": S.training_seconds(ckpt),
                **_trained(ckpt, before)}
    if kind == "planner":
        from laeutils.planning import runs

        name = job[1]
        out = runs.train_run(params, name, data, progress=progress,
                             live_log=Path(results) / "planners" / name / "diagnostics.csv")
        cache = runs.evaluation_cache(data, name)
        runs.evaluate_saved(params, name, _test_maps(params, data), data, cache=cache, progress=progress)
        tally = _tally(cache, out["train_s"])
        return {"job": job, **tally, "reused": out["reused"] and tally["reused"],  # the policy and its evaluation
                "episodes": out["episodes"], "threads": out["threads"]}
    if kind in ("planning", "floor"):
        from laeutils.planning import evaluation
        from laeutils.planning.cache import cache_for
        from laeutils.world import dataset as D

        maps, cache = _test_maps(params, data), cache_for(data, "planning")
        if kind == "floor":
            evaluation.placement_floors(params, maps, data, [job[1]], progress=progress, cache=cache)
        else:
            starts, (start, reward) = planning_starts(params), job[1:]
            first = next(iter(starts)) == start
            train = np.asarray(D.load_split(input_dir(data, "dataset"), "train", params).maps) if first else None
            evaluation.evaluate_heuristics(params, maps, data, {start: starts[start]}, [reward],
                                           oracle_kinds=[k for k in yardstick_rewards(params) if k == reward],
                                           progress=progress, train_maps=train, cache=cache,
                                           main_start=next(iter(starts)))
        return {"job": job, **_tally(cache)}
    if kind == "ablation":
        from laeutils.planning import ablations
        from laeutils.planning.cache import cache_for
        from laeutils.planning.evaluation import with_planning

        _, spacing, n_uavs, reward, slug = job
        cache = cache_for(data, "ablations", also=("planning_settings",))
        maps = ablations.test_subset(_test_maps(params, data), params["ablations"]["test_episodes"])
        ablations.evaluate(with_planning(params, static_spacing=spacing, n_uavs=n_uavs), maps, data, reward, slug, cache,
                           progress=progress)
        return {"job": job, **_tally(cache)}
    if kind == "setting":
        from laeutils.planning import ablations
        from laeutils.planning.cache import cache_for
        from laeutils.planning.evaluation import with_planning

        _, name, reward, slug = job
        ps = params["planning_settings"]
        cache = cache_for(data, "planning_settings")  # what notebook 09 reads
        maps = ablations.test_subset(_test_maps(params, data), ps["test_episodes"])
        ablations.evaluate(with_planning(params, **ablations.settings(params)[name]["overrides"]), maps, data, reward,
                           slug, cache, oracle_moves_per_axis=ps["oracle_moves_per_axis"], progress=progress)
        return {"job": job, **_tally(cache)}
    if kind in ("scaling", "long_run"):  # one run per (width, budget); the long run also writes its snapshots
        from laeutils.device import device_for
        from laeutils.reconstruction import scaling as S
        from laeutils.world import dataset as D

        _, width, epochs = job
        train = np.asarray(D.load_split(input_dir(data, "dataset"), "train", params).slots)
        folder = data / "recmae_scaling"
        before = _state_of(ckpt := S.checkpoint_path(folder, width, epochs))
        if kind == "scaling":  # adopts a shipped checkpoint
            S.train_run(params, train, folder, width, epochs, progress=progress, device=device_for(params))
        else:
            S.train_long_run(params, train, folder, width, epochs, params["recmae_scaling"]["long_run_snapshots"],
                             progress=progress, device=device_for(params))
        history = S.load_history(folder, width, epochs)
        return {"job": job, "epochs": len(history), "from_scratch_s": sum(h["time_s"] for h in history),
                **_trained(ckpt, before)}
    raise ValueError(f"job={job!r}: expected a job of {__name__} ({', '.join(KINDS)})")
