"""Train the planner runs two at a time, one thread each, before `dvc repro` collects them (`make repro`).

DVC runs a pipeline's stages one after another, and one planner training gains little from a second thread
(its step is Python-bound: `results/benchmarks/planning_speed.json`). This pool trains the `planner_runs`
entries in `jobs` worker processes of `threads` thread(s) each, with the function, data folder and settings
the stage `train_planner@<run>` uses (`runs.train_run`). The stage then finds the finished policy in
`data/planners/<run>/` and only evaluates it (`dvc repro`). A run whose finished policy is already there (or
shipped, `laeutils.shipped`) costs nothing; an interrupted run resumes.

    python -m laeutils.planning.pool [--jobs 2] [--threads 1] [--runs NAME ...]

It needs the upstream stages (dataset, recmae, planning_reconstructor): `make repro` runs them first.
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from laeutils.params import ParamError, load
from laeutils.paths import project_root


def _train_one(params: dict, name: str, data: str, results: str, threads: int) -> dict:
    """One run in a worker process: threads as notebook 07 sets them, then runs.train_run (its reward
    reconstructor runs on the params' device: planning.rewards)."""
    # imported in the worker, after spawn: the thread count must be set before torch starts its thread pools
    from laeutils import runtime
    from laeutils.planning import runs

    spec = params["planner_runs"][name]
    runtime.configure(threads, seed=spec["seed"])
    t0 = time.perf_counter()
    out = runs.train_run(params, name, Path(data), progress=True,
                         live_log=Path(results) / "planners" / name / "diagnostics.csv")
    return {"run": name, "reused": out["reused"], "episodes": out["episodes"], "wall_s": time.perf_counter() - t0,
            "threads": out["threads"]}


def train_all(params: dict, names: list[str], data: Path, results: Path, jobs: int = 2, threads: int = 1) -> list[dict]:
    """Train `names` (entries of planner_runs) in `jobs` processes; -> one summary per run, in finishing order."""
    unknown = [n for n in names if n not in params["planner_runs"]]
    if unknown:
        raise ParamError(f"runs {unknown} are not entries of planner_runs: {list(params['planner_runs'])}")
    for key, value in (("jobs", jobs), ("threads", threads)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ParamError(f"{key}={value!r} is not allowed: expected an integer >= 1")
    done = []
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as ex:
        futures = {ex.submit(_train_one, params, n, str(data), str(results), threads): n for n in names}
        for f in as_completed(futures):
            row = f.result()
            done.append(row)
            print(f"[{len(done)}/{len(names)}] {row['run']}: {'reused' if row['reused'] else 'trained'} "
                  f"({row['episodes']} episodes, {row['wall_s'] / 60:.1f} min)", flush=True)
    return done


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.planning.pool", description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2: the machine's cores)")
    ap.add_argument("--threads", type=int, default=1, help="threads per worker (default 1)")
    ap.add_argument("--runs", nargs="*", help="entries of planner_runs (default: all)")
    a = ap.parse_args(argv)
    root = project_root()
    params = load()
    names = a.runs or list(params["planner_runs"])
    t0 = time.perf_counter()
    train_all(params, names, root / "data", root / "results", a.jobs, a.threads)
    print(f"{len(names)} planner runs in {(time.perf_counter() - t0) / 60:.1f} min with {a.jobs} workers × "
          f"{a.threads} thread(s); `dvc repro` now evaluates them")


if __name__ == "__main__":
    main()
