"""Run the pipeline's long, independent computations two at a time, one thread each, before `dvc repro` collects
them (`make repro`).

DVC runs a pipeline's stages one after another, and one training or yardstick gains little from a second thread
(its step is Python-bound: `results/benchmarks/planning_speed.json`). This pool runs the jobs of
`laeutils.planning.jobs` in `jobs` worker processes of `threads` thread(s) each, the longest first, with the
functions, data folder and settings the stages use. Each stage then adopts the checkpoint or reads the cached
result in seconds. A job already done (or shipped, `laeutils.shipped`) costs seconds; an interrupted one resumes.

    python -m laeutils.pool repro [--jobs 2]     `make repro`: REPRO's five steps, the two phases between DVC's
    python -m laeutils.pool reconstructors [--jobs 2] [--threads 1]   RecMAE, the AE, RecMAE-TPS (after the dataset)
    python -m laeutils.pool planning [--jobs 2] [--threads 1] [--runs NAME ...] [--no-yardsticks]
        every planner run (trained, then evaluated on the test episodes) and the yardsticks of notebooks 06 and 10
        (after planning_reconstructor)
    python -m laeutils.pool settings | scaling [--jobs 2] [--threads 1]   `make studies`: notebook 09's yardsticks per
        setting and reward (after planning_reconstructor), notebook 11's RecMAE runs per width and budget

Each phase writes results/timings/pool/<phase>.json (the studies': results/studies/timings/pool/<phase>.json):
every job's wall time, threads, what it computed and its length from scratch (what its results took when
computed), the phase's wall time, and the phase's wall time from scratch on its workers (`makespan`), which the
summary's from-scratch estimate uses.
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from laeutils.io import save_json
from laeutils.params import ParamError, load
from laeutils.paths import project_root, rel
from laeutils.planning import jobs as J

PHASES = ("reconstructors", "planning")  # make repro's
STUDY_PHASES = ("settings", "scaling")  # make studies' (notebooks 09 and 11)
REPRO = (("dvc", "repro", "dataset"), "reconstructors", ("dvc", "repro", "planning_reconstructor"), "planning",
         ("dvc", "repro", "summary"))  # `make repro`: DVC's stages, each pool phase before the stages that use it


def _die_with_parent() -> None:
    """A worker's initializer: on Linux the worker gets SIGTERM when the pool's process dies (an interrupted
    `make repro` leaves no worker computing on); elsewhere a no-op."""
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1


def _quiet_bars() -> None:
    """No progress bars in a worker. Its jobs run with progress=False, but the reconstruction API's own bar (any
    batch of >= 50 slots, such as each candidate cell of the TPS placement floor) would print hundreds of bars per
    job into the phase's log. The pool prints one line per finished job instead."""
    os.environ["LAE_PROGRESS"] = "off"


def _init_worker() -> None:
    """A worker's initializer: _die_with_parent, then _quiet_bars."""
    _die_with_parent()
    _quiet_bars()


def _one(params: dict, job: tuple, data: str, results: str, threads: int) -> dict:
    """One job in a worker process: threads and seed as its notebook sets them, then jobs.run."""
    from laeutils import runtime  # after spawn: the thread count must be set before torch starts its pools

    runtime.configure(threads, seed=J.seed_of(params, job))
    t0 = time.perf_counter()
    out = J.run(params, job, Path(data), Path(results))
    return {**out, "job": list(job), "wall_s": time.perf_counter() - t0, "threads": out.get("threads", threads)}


def run_all(params: dict, todo: list[tuple], data: Path, results: Path, jobs: int = 2, threads: int = 1) -> list[dict]:
    """Run `todo` (jobs of laeutils.planning.jobs) in `jobs` processes, the longest (jobs.cost) first;
    -> one summary per job, in finishing order. A failed job raises once the others have finished."""
    for key, value in (("jobs", jobs), ("threads", threads)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ParamError(f"{key}={value!r} is not allowed: expected an integer >= 1")
    for job in todo:  # a job the profile does not define fails here, by name, before any worker starts
        J.check(params, job)
    order = sorted(todo, key=lambda j: -J.cost(params, j))
    done, failed = [], []
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"), initializer=_init_worker) as ex:
        futures = {ex.submit(_one, params, j, str(data), str(results), threads): j for j in order}
        for f in as_completed(futures):
            try:
                row = f.result()
            except Exception as e:  # noqa: BLE001 (reported below, after the other jobs)
                failed.append((futures[f], e))
                print(f"[{len(done) + len(failed)}/{len(order)}] {futures[f]}: FAILED ({e})", flush=True)
                continue
            done.append(row)
            what = {True: "reused", False: "computed"}.get(row.get("reused"), "done")  # a training: adopted or trained
            print(f"[{len(done) + len(failed)}/{len(order)}] {tuple(row['job'])}: {what} "
                  f"({row['wall_s'] / 60:.1f} min)", flush=True)
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(order)} jobs failed, the first {failed[0][0]}: {failed[0][1]}") \
            from failed[0][1]
    return done


def makespan(seconds, workers: int) -> float:
    """The wall time of jobs of these lengths on `workers` workers, the longest first, each to the first free one."""
    load = [0.0] * workers
    for s in sorted(seconds, reverse=True):
        load[load.index(min(load))] += s
    return max(load)


def phase_jobs(params: dict, phase: str, runs=None, yardsticks: bool = True) -> list[tuple]:
    """The jobs of `phase` (one of PHASES)."""
    if phase == "reconstructors":
        return J.reconstructor_jobs(params)
    if phase == "planning":
        return J.planner_jobs(params, runs) + (J.planning_jobs(params) + J.ablation_jobs(params) if yardsticks else [])
    if phase == "settings":
        return J.settings_jobs(params)
    if phase == "scaling":
        return J.scaling_jobs(params)
    raise ParamError(f"phase={phase!r} is not allowed: expected one of {list(PHASES + STUDY_PHASES)}")


def timing_file(root: Path, phase: str) -> Path:
    """Where a phase's timing goes: results/timings/pool/ (make repro's) or results/studies/timings/pool/."""
    return root / "results" / ("studies/timings" if phase in STUDY_PHASES else "timings") / "pool" / f"{phase}.json"


def repro(jobs: int = 2, threads: int = 1) -> None:
    """REPRO's steps in the project at the working directory, each pool phase as its own process."""
    for step in REPRO:
        cmd = list(step) if isinstance(step, tuple) else [sys.executable, "-m", "laeutils.pool", step, "--jobs",
                                                           str(jobs), "--threads", str(threads)]
        print(f"== {' '.join(['python', *cmd[1:]] if isinstance(step, str) else cmd)}", flush=True)
        subprocess.run(cmd, check=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.pool", description=__doc__.split("\n\n")[0])
    ap.add_argument("phase", choices=(*PHASES, *STUDY_PHASES, "repro"))
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2: the machine's cores)")
    ap.add_argument("--threads", type=int, default=1, help="threads per worker (default 1)")
    ap.add_argument("--runs", nargs="*", help="planning: entries of planner_runs (default: all)")
    ap.add_argument("--no-yardsticks", action="store_true", help="planning: the planner runs only")
    a = ap.parse_args(argv)
    if a.phase == "repro":
        return repro(a.jobs, a.threads)
    root, params = project_root(), load()
    todo = phase_jobs(params, a.phase, a.runs, not a.no_yardsticks)
    t0 = time.perf_counter()
    rows = run_all(params, todo, root / "data", root / "results", a.jobs, a.threads)
    wall = time.perf_counter() - t0
    out = timing_file(root, a.phase)
    scratch = [r["from_scratch_s"] for r in rows]
    save_json(out, {"phase": a.phase, "step": (PHASES + STUDY_PHASES).index(a.phase), "profile": params["profile"],
                    "workers": a.jobs, "threads": a.threads,
                    "wall_s": round(wall, 1), "jobs_s": round(sum(r["wall_s"] for r in rows), 1),
                    # without checkpoints or cached results: the jobs' work, and its wall time on the workers
                    "jobs_from_scratch_s": round(sum(scratch), 1),
                    "from_scratch_makespan_s": round(makespan(scratch, a.jobs), 1),
                    "untimed": sum(r.get("untimed", 0) for r in rows),
                    "jobs": [{**r, "wall_s": round(r["wall_s"], 1)} for r in rows]})
    print(f"{len(rows)} jobs in {wall / 60:.1f} min with {a.jobs} workers × {a.threads} thread(s) "
          f"({sum(r['wall_s'] for r in rows) / 60:.1f} min of jobs); {rel(out)}; `dvc repro` now collects them")


if __name__ == "__main__":
    main()
