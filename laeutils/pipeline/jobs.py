"""The pipeline's long computations as independent jobs, so that `laeutils.pipeline.pool` runs them two at a time
(DVC runs its stages one after another, and one of these gains little from a second thread).

Each job writes where its stage looks first: a trained checkpoint or policy into data/<folder>/, a yardstick's
or an evaluation's result into its cache (laeutils.planning.cache). The stage then adopts or reads it in
seconds, and computes itself whatever no job did, so a job list that misses something costs time, never a
wrong number.

    reconstructor_jobs / planner_jobs / planning_jobs / ablation_jobs(params)   the jobs of each stage
    settings_jobs / scaling_jobs(params)  the studies' (notebooks 09 and 11, `make studies`)
    run(params, job, data, results)       compute one job (in a worker process: threads already set)

A job is a frozen dataclass of one registered kind (KINDS): Reconstructor(section), PlannerJob(run),
Planning(start, reward), Floor(reward), Ablation(spacing, n_uavs, reward, slug), Setting(name, reward, slug),
Scaling(width, epochs), LongRun(width, epochs). Its `key()`, ("planning", "quadrants", "stage1") say, is how the
pool's timing files and messages name it, and `from_key` reads one back. Its `cost` is its rough length (min on one
core of the cpu profile, from results/timings/ and the caches' compute times), only to start the longest first.
"""
from __future__ import annotations

from dataclasses import astuple, dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from laeutils.core.params import run_episodes
from laeutils.core.paths import input_dir
from laeutils.planning.protocol import planning_rewards, planning_starts, yardstick_rewards

RECONSTRUCTORS = ("recmae", "ae", "recmae_tps")  # notebooks 03 and 04's trainings (their params sections)
SETTINGS_REWARDS = ("stage1", "tuned", "tps")  # notebook 09's reward reconstructors (the notebook reads it here)
SETTINGS_SLUGS = ("random", "greedy", "oracle", "floor")  # what notebook 09 evaluates per setting and reward
# (laeutils.planning.ablations.evaluate_settings; tests/test_pool.py checks that the jobs leave it nothing)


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
    from laeutils.core.io import sha256_file

    return sha256_file(ckpt) if ckpt.is_file() else None


def _trained(ckpt: Path, before: str | None) -> dict:
    """{"computed": 1, "reused": False} when the job trained (its checkpoint changed and is not the shipped file),
    else {"computed": 0, "reused": True}: what `fresh_repro` counts as a recomputed shipped result."""
    from laeutils.core import shipped
    from laeutils.core.io import sha256_file

    trained = sha256_file(ckpt) != before and not shipped.is_copy(ckpt)
    return {"computed": int(trained), "reused": not trained}


KINDS: dict[str, type] = {}  # kind -> its Job class


def job(cls):
    """Register a Job class under its `kind` (a frozen dataclass)."""
    cls = dataclass(frozen=True)(cls)
    KINDS[cls.kind] = cls
    return cls


class Job:
    """One computation of a pool phase. Its fields name it; `run` computes it in a worker process (threads and
    seed already set; imports inside `run`, so that a worker starts light)."""

    kind: ClassVar[str]

    def key(self) -> tuple:
        return (self.kind, *astuple(self))

    def check(self, params: dict) -> None:
        """Refuse, by name, a job the parameters do not define."""

    def cost(self, params: dict) -> float:
        raise NotImplementedError

    def seed(self, params: dict) -> int:
        """The global seed the job's notebook sets before it (its stage's `seed_section`)."""
        return params["planning"]["seed"]

    def run(self, params: dict, data: Path, results: Path, progress: bool) -> dict:
        raise NotImplementedError


@job
class Reconstructor(Job):
    """Notebook 03's or 04's training of one learned reconstructor (its params section)."""

    kind: ClassVar[str] = "reconstructor"
    section: str

    def check(self, params):
        if self.section not in RECONSTRUCTORS:
            raise ValueError(f"job={self.key()!r}: expected ('reconstructor', one of {list(RECONSTRUCTORS)})")

    def cost(self, params):
        return {"recmae": 50.0, "ae": 15.0, "recmae_tps": 25.0}[self.section] * params[self.section]["epochs"] / 120

    def seed(self, params):
        return params[self.section]["seed"]

    def run(self, params, data, results, progress):
        from laeutils.core.checkpoint import load_checkpoint
        from laeutils.core.device import device_for
        from laeutils.reconstruction import seeds as S
        from laeutils.world import dataset as D

        model = next(m for m, s in S.SECTIONS.items() if s == self.section)
        train = D.load_split(input_dir(data, "dataset"), "train", params)
        ckpt = data / self.section / "checkpoint.pt"
        before = _state_of(ckpt)
        S.train(params, model, params[self.section]["seed"], np.asarray(train.slots), ckpt, progress=progress,
                device=device_for(params))  # adopts a finished checkpoint with these settings (data/ or shipped)
        return {"epochs": len(load_checkpoint(ckpt)["history"]), "from_scratch_s": S.training_seconds(ckpt),
                **_trained(ckpt, before)}


@job
class PlannerJob(Job):
    """Notebook 07's training of one `planner_runs` entry, and its saved policy's test evaluation."""

    kind: ClassVar[str] = "planner"
    run_name: str

    def check(self, params):
        if self.run_name not in params["planner_runs"]:
            raise ValueError(f"job={self.key()!r}: {self.run_name!r} is not an entry of planner_runs: "
                             f"{list(params['planner_runs'])}")

    def cost(self, params):
        run = params["planner_runs"][self.run_name]
        return 12.0 * run_episodes(params, run) / 2000 * (0.5 + run["n_uavs"] / 8) + 1.5

    def seed(self, params):
        return params["planner_runs"][self.run_name]["seed"]

    def run(self, params, data, results, progress):
        from laeutils.planning import runs

        out = runs.train_run(params, self.run_name, data, progress=progress,
                             live_log=Path(results) / "planners" / self.run_name / "diagnostics.csv")
        cache = runs.evaluation_cache(data, self.run_name)
        runs.evaluate_saved(params, self.run_name, _test_maps(params, data), data, cache=cache, progress=progress)
        tally = _tally(cache, out["train_s"])
        return {**tally, "reused": out["reused"] and tally["reused"],  # the policy and its evaluation
                "episodes": out["episodes"], "threads": out["threads"]}


@job
class Planning(Job):
    """Notebook 06's heuristics from one start under one reward (the oracle too under a yardstick reward; the open
    loop and the present-field oracle too from the main start)."""

    kind: ClassVar[str] = "planning"
    start: str
    reward: str

    def cost(self, params):
        first = self.start == next(iter(planning_starts(params)))
        per = 0.35 * (2 if first else 1) if self.reward in yardstick_rewards(params) else 0.02
        return per * params["dataset"]["test_episodes"] * params["planning"]["n_uavs"] / 4

    def run(self, params, data, results, progress):
        from laeutils.planning import evaluation
        from laeutils.planning.cache import cache_for
        from laeutils.world import dataset as D

        maps, cache, starts = _test_maps(params, data), cache_for(data, "planning"), planning_starts(params)
        first = next(iter(starts)) == self.start
        train = np.asarray(D.load_split(input_dir(data, "dataset"), "train", params).maps) if first else None
        evaluation.evaluate_heuristics(params, maps, data, {self.start: starts[self.start]}, [self.reward],
                                       oracle_kinds=[k for k in yardstick_rewards(params) if k == self.reward],
                                       progress=progress, train_maps=train, cache=cache, main_start=next(iter(starts)))
        return _tally(cache)


@job
class Floor(Job):
    """Notebook 06's placement floor under one yardstick reward."""

    kind: ClassVar[str] = "floor"
    reward: str

    def cost(self, params):
        return 0.55 * params["dataset"]["test_episodes"]

    def run(self, params, data, results, progress):
        from laeutils.planning import evaluation
        from laeutils.planning.cache import cache_for

        cache = cache_for(data, "planning")
        evaluation.placement_floors(params, _test_maps(params, data), data, [self.reward], progress=progress, cache=cache)
        return _tally(cache)


_SLUG_COST = {"floor": 0.55, "oracle": 0.28}  # min per test episode and 4 UAVs; a heuristic: 0.02


def _yardstick(params: dict, data: Path, cache, test_episodes: int | None, planning: dict, reward: str, slug: str,
               progress: bool, **kw) -> dict:
    """A heuristic or yardstick `slug` under `reward` on the first `test_episodes` test episodes, with the planning
    section changed by `planning`, into `cache` (notebooks 09 and 10's evaluate)."""
    from laeutils.planning import ablations
    from laeutils.planning.evaluation import with_planning

    maps = ablations.test_subset(_test_maps(params, data), test_episodes)
    ablations.evaluate(with_planning(params, **planning), maps, data, reward, slug, cache, progress=progress, **kw)
    return _tally(cache)


@job
class Ablation(Job):
    """Notebook 10's heuristic or yardstick `slug` for one configuration of either sweep, under one reward."""

    kind: ClassVar[str] = "ablation"
    spacing: int | None
    n_uavs: int
    reward: str
    slug: str

    def cost(self, params):
        n = params["ablations"]["test_episodes"] or params["dataset"]["test_episodes"]
        return _SLUG_COST.get(self.slug, 0.02) * n * self.n_uavs / 4

    def run(self, params, data, results, progress):
        from laeutils.planning.cache import cache_for

        return _yardstick(params, data, cache_for(data, "ablations", also=("planning_settings",)),
                          params["ablations"]["test_episodes"], {"static_spacing": self.spacing, "n_uavs": self.n_uavs},
                          self.reward, self.slug, progress)


@job
class Setting(Job):
    """Notebook 09's heuristic or yardstick `slug` in one planning setting, under one reward."""

    kind: ClassVar[str] = "setting"
    name: str
    reward: str
    slug: str

    def cost(self, params):
        n = params["planning_settings"]["test_episodes"] or params["dataset"]["test_episodes"]
        return _SLUG_COST.get(self.slug, 0.02) * n

    def run(self, params, data, results, progress):
        from laeutils.planning.ablations import settings
        from laeutils.planning.cache import cache_for

        ps = params["planning_settings"]
        return _yardstick(params, data, cache_for(data, "planning_settings"),  # what notebook 09 reads
                          ps["test_episodes"], settings(params)[self.name]["overrides"], self.reward, self.slug, progress,
                          oracle_moves_per_axis=ps["oracle_moves_per_axis"])


@job
class Scaling(Job):
    """Notebook 11's training of one RecMAE run of width D for E epochs (a shipped checkpoint is adopted)."""

    kind: ClassVar[str] = "scaling"
    width: int
    epochs: int

    def cost(self, params):  # RecMAE's 23.6 s per epoch at D = 64 (notebook 03 on a pool worker), ∝ D
        return 0.4 * self.epochs * self.width / 64

    def seed(self, params):
        return params["recmae_scaling"]["seed"]

    def train(self, params, train, folder, progress):
        from laeutils.core.device import device_for
        from laeutils.reconstruction import scaling as S

        S.train_run(params, train, folder, self.width, self.epochs, progress=progress, device=device_for(params))

    def run(self, params, data, results, progress):
        from laeutils.reconstruction import scaling as S
        from laeutils.world import dataset as D

        train = np.asarray(D.load_split(input_dir(data, "dataset"), "train", params).slots)
        folder = data / "recmae_scaling"
        before = _state_of(ckpt := S.checkpoint_path(folder, self.width, self.epochs))
        self.train(params, train, folder, progress)
        history = S.load_history(folder, self.width, self.epochs)
        return {"epochs": len(history), "from_scratch_s": sum(h["time_s"] for h in history), **_trained(ckpt, before)}


@job
class LongRun(Scaling):
    """Notebook 11's long run: one schedule of E epochs at width D, its snapshots written on the way."""

    kind: ClassVar[str] = "long_run"

    def train(self, params, train, folder, progress):
        from laeutils.core.device import device_for
        from laeutils.reconstruction import scaling as S

        S.train_long_run(params, train, folder, self.width, self.epochs, params["recmae_scaling"]["long_run_snapshots"],
                         progress=progress, device=device_for(params))


def reconstructor_jobs(params: dict) -> list[Job]:
    return [Reconstructor(s) for s in RECONSTRUCTORS]


def planner_jobs(params: dict, names=None) -> list[Job]:
    names = list(params["planner_runs"]) if names is None else list(names)
    unknown = [n for n in names if n not in params["planner_runs"]]
    if unknown:
        raise ValueError(f"runs {unknown} are not entries of planner_runs: {list(params['planner_runs'])}")
    return [PlannerJob(n) for n in names]


def planning_jobs(params: dict) -> list[Job]:
    """Notebook 06's results: the heuristics (and under the yardstick rewards the oracle, from the first start also
    the open loop) per (start, reward), and the placement floor per yardstick reward."""
    return ([Planning(s, k) for s in planning_starts(params) for k in planning_rewards(params)]
            + [Floor(k) for k in yardstick_rewards(params)])


def ablation_jobs(params: dict) -> list[Job]:
    """Notebook 10's yardsticks and heuristics, per configuration of either sweep and reward of planning.rewards
    (its policies are evaluated by the notebook: seconds each, and only once they are trained)."""
    from laeutils.planning.ablations import ablation_configs

    configs = {(s, m) for found in ablation_configs(params).values() for s, m, _ in found}
    return [Ablation(s, m, k, slug) for s, m in sorted(configs, key=lambda c: (c[0] is None, c[0] or 0, c[1]))
            for k in yardstick_rewards(params) for slug in params["ablations"]["yardsticks"]]


def settings_jobs(params: dict) -> list[Job]:
    """Notebook 09's results: Random, Greedy, the oracle and the floor per setting and reward reconstructor; the
    floor once per (start, footprint), which is all it depends on (two workers would otherwise compute it twice)."""
    from laeutils.planning.ablations import settings

    out, floors = [], set()
    for name, s in settings(params).items():
        pl = {**params["planning"], **s["overrides"]}
        first = (key := repr((pl["init_positions"], pl["uav_footprint"]))) not in floors
        floors.add(key)
        out += [Setting(name, k, slug) for k in SETTINGS_REWARDS for slug in SETTINGS_SLUGS if slug != "floor" or first]
    return out


def scaling_jobs(params: dict) -> list[Job]:
    """Notebook 11's trainings: one RecMAE run per (width D, budget E epochs), and the long run of the recmae
    section's width (snapshots on its way) when the profile asks for one."""
    sc = params["recmae_scaling"]
    long = [LongRun(int(params["recmae"]["embed_dim"]), int(sc["long_run_epochs"]))] if sc["long_run_epochs"] else []
    return [Scaling(int(d), int(e)) for d in sc["embed_dims"] for e in sc["epochs"]] + long


def from_key(key) -> Job:
    """The job a key names: ("planner", "madp-stage1-s0") -> PlannerJob("madp-stage1-s0"); a Job is returned as is."""
    if isinstance(key, Job):
        return key
    if not isinstance(key, (tuple, list)) or not key or key[0] not in KINDS:
        raise ValueError(f"job={key!r}: expected a Job or a key whose first item is one of {list(KINDS)}")
    try:
        return KINDS[key[0]](*key[1:])
    except TypeError as e:
        raise ValueError(f"job={key!r}: {e}") from None


def check(params: dict, job) -> None:
    """Refuse, by name, a job that is not one of this module's for `params` (an unknown kind, planner run or
    reconstructor): a pool given one fails before any worker starts, not with a bare KeyError inside one."""
    from_key(job).check(params)


def cost(params: dict, job) -> float:
    """Rough minutes on one core of the cpu profile (only the order matters: the longest first)."""
    return from_key(job).cost(params)


def seed_of(params: dict, job) -> int:
    """The global seed the job's notebook sets before it (its stage's `seed_section`)."""
    return from_key(job).seed(params)


def run(params: dict, job, data: Path, results: Path, progress: bool = False) -> dict:
    """Compute one job; -> {"job": its key, "reused": bool, ...}."""
    job = from_key(job)
    return {"job": job.key(), **job.run(params, Path(data), Path(results), progress)}
