"""Run the pipeline's long, independent computations two at a time, one thread each, before `dvc repro` collects
them (`make repro`).

DVC runs a pipeline's stages one after another, and one training or yardstick gains little from a second thread
(its step is Python-bound: `results/benchmarks/planning_speed.json`). This pool runs the jobs of
`laeutils.pipeline.jobs` in `jobs` worker processes of `threads` thread(s) each, the longest first, with the
functions, data folder and settings the stages use. Each stage then adopts the checkpoint or reads the cached
result in seconds. A job already done (or shipped, `laeutils.core.shipped`) costs seconds; an interrupted one resumes.

    python -m laeutils.pipeline.pool repro [--jobs 2]     `make repro`: REPRO's six steps, the two phases between DVC's
    python -m laeutils.pipeline.pool reconstructors [--jobs 2] [--threads 1]   RecMAE, the AE, RecMAE-TPS (after the dataset)
    python -m laeutils.pipeline.pool planning [--jobs 2] [--threads 1] [--runs NAME ...] [--no-yardsticks]
        every planner run (trained, then evaluated on the test episodes) and the yardsticks of notebooks 06 and 10
        (after planning_reconstructor)
    python -m laeutils.pipeline.pool settings | scaling [--jobs 2] [--threads 1]   `make studies`: notebook 09's yardsticks per
        setting and reward (after planning_reconstructor), notebook 11's RecMAE runs per width and budget

On a Dask cluster (`--scheduler tcp://HOST:8786`, or LAE_SCHEDULER) the same jobs go to its workers through
distributed's concurrent.futures executor instead of the local processes (`docs/pipeline.md`: a cluster on one
machine, on SLURM, on GPU workers). The workers must see the client's project folder on a shared filesystem, at the
same path: they read the dataset and the upstream checkpoints from `data/` and write their results there, as the
local workers do, through atomic writes (a worker lost mid-job leaves no half-written file). Before any job is
submitted, `check_cluster` asks every worker whether it sees the project folder, runs the same code and runs one
job at a time (jobs seed the process's global random generators); a worker that does not is named. A worker lost
mid-job is replaced by the scheduler, which reruns the job elsewhere (an interrupted training resumes from its
checkpoint); a job that fails on every try is reported by name.

Each phase writes results/timings/pool/<phase>.json (the studies': results/studies/timings/pool/<phase>.json):
every job's wall time, threads, what it computed and its length from scratch (what its results took when
computed), the phase's wall time, and the phase's wall time from scratch on its workers (`makespan`), which the
summary's from-scratch estimate uses.
"""
from __future__ import annotations

import argparse
import ctypes
import multiprocessing as mp
import os
import secrets
import signal
import subprocess
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from laeutils.core import deps
from laeutils.core.io import atomic_write_text, save_json
from laeutils.core.params import ParamError, load
from laeutils.core.paths import project_root, rel
from laeutils.pipeline import jobs as J

PHASES = ("reconstructors", "planning")  # make repro's
STUDY_PHASES = ("settings", "scaling")  # make studies' (notebooks 09 and 11)
REPRO = (("dvc", "repro", "dataset"), "reconstructors", ("dvc", "repro", "planning_reconstructor"), "planning",
         ("dvc", "repro", "channel_model", "summary"), ("python", "-m", "laeutils.reporting.summary", "--times"))
# `make repro`: DVC's stages, each pool phase before the stages that use it (notebook 01 by name: no stage reads its
# figures), then the stage times (outside DVC: a measurement that no stage reads, results/timings/stages.md)


def _die_with_parent() -> None:
    """A worker's initializer: on Linux the worker gets SIGTERM when the pool's process dies (an interrupted
    `make repro` leaves no worker computing on); elsewhere a no-op."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1


def _quiet_bars() -> None:
    """No progress bars in a worker. Its jobs run with progress=False, but the reconstruction API's own bar (any
    batch of >= 50 slots, such as each candidate cell of the TPS placement floor) would print hundreds of bars per
    job into the phase's log. The pool prints one line per finished job instead."""
    os.environ["LAE_PROGRESS"] = "off"


# glibc's steady-state thresholds: allocations below 32 MiB from the heap, which is trimmed above 64 MiB free
MMAP_THRESHOLD, TRIM_THRESHOLD = 32 << 20, 64 << 20


def _heap_malloc() -> None:
    """Undo Dask's MALLOC_TRIM_THRESHOLD_ in a worker process (Linux, glibc). The nanny sets it to 64 kB for its
    workers (so that they hand freed memory back), and setting any malloc threshold also fixes glibc's mmap threshold
    at 128 kB: every tensor above it (a 256 x 256 float32 matmul's output) is mapped and unmapped afresh. Measured on
    a worker here, two loops of 300 such matmuls: 73,369 minor page faults and 0.76 s of system time, 189 and 0.01 s
    after this call. A worker runs one job at a time and frees its memory when the job ends."""
    if sys.platform.startswith("linux") and "MALLOC_TRIM_THRESHOLD_" in os.environ:
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-3, MMAP_THRESHOLD)  # M_MMAP_THRESHOLD
        libc.mallopt(-1, TRIM_THRESHOLD)  # M_TRIM_THRESHOLD


def _as_dask_worker(root: str) -> None:
    """A job's start on a Dask worker: glibc's heap back (_heap_malloc), the worker's statistical profiler off, and
    the client's project folder as the cwd. The profiler walks the running job's Python stack every 10 ms for the
    dashboard, and the jobs are Python-bound (a smoke yardstick took 13-19 s with it, 6.6-9.3 s without, on this
    noisy 2-core VM). A worker replaced after a crash starts it again, so every job stops it."""
    from distributed import get_worker  # a worker entry point: distributed is already imported here

    _heap_malloc()
    worker = get_worker()
    if (profiler := worker.periodic_callbacks.get("profile")) is not None:
        worker.loop.add_callback(profiler.stop)  # thread-safe: the callback belongs to the worker's event loop
    if Path.cwd() != Path(root):
        os.chdir(root)  # one job at a time per worker (check_cluster): the cwd is this job's


def _one(params: dict, job: J.Job, data: str, results: str, threads: int, root: str | None = None) -> dict:
    """One job in a worker process: threads and seed as its notebook sets them, then jobs.run. `root`: the
    client's project folder, where a Dask worker works (started elsewhere, it would find no project or another)."""
    from laeutils.pipeline import runtime  # after spawn: the thread count must be set before torch starts its pools

    if root is not None:
        _as_dask_worker(root)
    _quiet_bars()
    runtime.configure(threads, seed=J.seed_of(params, job))
    t0 = time.perf_counter()
    out = J.run(params, job, Path(data), Path(results))
    return {**out, "job": list(out["job"]), "wall_s": time.perf_counter() - t0, "threads": out.get("threads", threads)}


def code_digest(root: str | Path | None = None) -> str:
    """What a worker runs: the digest of the code of the pool and the jobs' modules (deps.source_digest, no
    docstrings or comments) under `root` (default: the laeutils this process imports)."""
    root = Path(root) if root is not None else Path(__file__).resolve().parents[2]
    return deps.source_digest(("laeutils.pipeline.pool", "laeutils.pipeline.jobs"), root)


def _worker_view(probe: str, root: str) -> dict:
    """Run on each Dask worker by check_cluster: what it reads in the client's probe file, whether it sees the
    client's project folder, and the digest of the code it imports."""
    p = Path(probe)
    return {"probe": p.read_text() if p.is_file() else None, "root": (Path(root) / "dvc.yaml").is_file(),
            "code": code_digest()}


def check_cluster(client, data: Path, root: Path) -> int:
    """The number of workers of a Dask cluster, once every one of them is fit to run the pool's jobs: it runs one
    job at a time (its jobs seed the process's global random generators, so two at once would mix their draws),
    it sees the client's `data` folder (a probe file written there is read back) and project folder, and it runs
    the client's code (`code_digest`). Raises RuntimeError naming each unfit worker and what to change."""
    workers = client.scheduler_info(n_workers=-1)["workers"]
    if not workers:
        raise RuntimeError(f"the Dask cluster at {client.scheduler.address} has no workers: start some "
                           "(`dask worker ADDRESS --nworkers 2 --nthreads 1`, docs/pipeline.md)")
    token, probe = secrets.token_hex(8), Path(data) / f".dask-probe-{os.getpid()}"
    probe.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(probe, token)
    try:
        views = client.run(_worker_view, str(probe), str(root))
    finally:
        probe.unlink(missing_ok=True)
    mine, bad = code_digest(), []
    for address, info in sorted(workers.items()):
        view = views.get(address, {})
        if info["nthreads"] != 1:
            bad.append(f"{address} runs {info['nthreads']} threads: start workers with --nthreads 1 "
                       "(each job sets its own torch threads: pool --threads)")
        if view.get("probe") != token or not view.get("root"):
            bad.append(f"{address} does not see {rel(data)} of this project at {root}: the workers need the "
                       "project folder on a shared filesystem, at the same path")
        elif view.get("code") != mine:
            bad.append(f"{address} imports other laeutils code than this client (code digest "
                       f"{str(view.get('code'))[:12]} against {mine[:12]}): install the same checkout")
    if bad:
        raise RuntimeError("Dask workers unfit for the pool's jobs:\n  " + "\n  ".join(bad))
    return len(workers)


@contextmanager
def _executor(jobs: int, scheduler: str | None, data: Path, root: Path, retries: int) -> Iterator[tuple[Executor, int]]:
    """(executor, its workers): `jobs` local spawned processes, or the Dask cluster at `scheduler` (its workers
    checked by check_cluster; a job that raises is tried `retries` more times)."""
    if scheduler is None:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"), initializer=_die_with_parent) as ex:
            yield ex, jobs
        return
    from distributed import Client  # 0.9 s to import, and only a cluster run needs it

    with Client(scheduler, timeout="30s") as client:
        n = check_cluster(client, data, root)
        print(f"Dask cluster {scheduler}: {n} workers of one thread", flush=True)
        with client.get_executor(pure=False, retries=retries) as ex:
            yield ex, n


class Finished(list):
    """run_all's summaries, one per job, and the number of `workers` that ran them."""

    def __init__(self, rows, workers: int):
        super().__init__(rows)
        self.workers = workers


def run_all(params: dict, todo: list[J.Job], data: Path, results: Path, jobs: int = 2, threads: int = 1,
            scheduler: str | None = None, retries: int = 0) -> list[dict]:
    """Run `todo` (jobs of laeutils.pipeline.jobs) in `jobs` processes, or on the Dask cluster at `scheduler`
    (its workers instead of `jobs`; a job that raises is tried `retries` more times), the longest (jobs.cost)
    first; -> one summary per job, in finishing order. A failed job raises once the others have finished."""
    for key, value, least in (("jobs", jobs, 1), ("threads", threads, 1), ("retries", retries, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ParamError(f"{key}={value!r} is not allowed: expected an integer >= {least}")
    if scheduler is not None and not (isinstance(scheduler, str) and "://" in scheduler):
        raise ParamError(f"scheduler={scheduler!r} is not allowed: expected a Dask scheduler address such as "
                         "tcp://HOST:8786")
    todo = [J.from_key(job) for job in todo]  # a Job, or its key
    for job in todo:  # a job the profile does not define fails here, by name, before any worker starts
        job.check(params)
    order = sorted(todo, key=lambda j: -j.cost(params))
    done, failed = [], []
    root = str(project_root()) if scheduler is not None else None
    if scheduler is not None:  # the paths as the workers, working elsewhere, find them
        data, results = Path(data).resolve(), Path(results).resolve()
    with _executor(jobs, scheduler, data, Path(root or "."), retries) as (ex, workers):
        futures = {ex.submit(_one, params, j, str(data), str(results), threads, root): j for j in order}
        for f in as_completed(futures):
            try:
                row = f.result()
            except Exception as e:  # noqa: BLE001 (reported below, after the other jobs)
                failed.append((futures[f], e))
                print(f"[{len(done) + len(failed)}/{len(order)}] {futures[f].key()}: FAILED ({e})", flush=True)
                continue
            done.append(row)
            what = {True: "reused", False: "computed"}.get(row.get("reused"), "done")  # a training: adopted or trained
            print(f"[{len(done) + len(failed)}/{len(order)}] {tuple(row['job'])}: {what} "
                  f"({row['wall_s'] / 60:.1f} min)", flush=True)
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(order)} jobs failed, the first {failed[0][0].key()}: {failed[0][1]}") \
            from failed[0][1]
    return Finished(done, workers)


def makespan(seconds, workers: int) -> float:
    """The wall time of jobs of these lengths on `workers` workers, the longest first, each to the first free one."""
    load = [0.0] * workers
    for s in sorted(seconds, reverse=True):
        load[load.index(min(load))] += s
    return max(load)


def phase_jobs(params: dict, phase: str, runs=None, yardsticks: bool = True) -> list[J.Job]:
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


def repro(jobs: int = 2, threads: int = 1, scheduler: str | None = None) -> None:
    """REPRO's steps in the project at the working directory, each pool phase as its own process (on the Dask
    cluster at `scheduler` if given)."""
    for step in REPRO:
        if isinstance(step, str):  # a pool phase
            cmd = [sys.executable, "-m", "laeutils.pipeline.pool", step, "--jobs", str(jobs), "--threads", str(threads),
                   *(("--scheduler", scheduler) if scheduler else ())]
        else:  # a command; "python" is this interpreter
            cmd = [sys.executable, *step[1:]] if step[0] == "python" else list(step)
        print(f"== {' '.join(['python', *cmd[1:]] if cmd[0] == sys.executable else cmd)}", flush=True)
        subprocess.run(cmd, check=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.pipeline.pool", description=__doc__.split("\n\n")[0])
    ap.add_argument("phase", choices=(*PHASES, *STUDY_PHASES, "repro"))
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2: the machine's cores)")
    ap.add_argument("--threads", type=int, default=1, help="threads per worker (default 1)")
    ap.add_argument("--runs", nargs="*", help="planning: entries of planner_runs (default: all)")
    ap.add_argument("--no-yardsticks", action="store_true", help="planning: the planner runs only")
    ap.add_argument("--scheduler", default=os.environ.get("LAE_SCHEDULER") or None,
                    help="a Dask scheduler's address (tcp://HOST:8786; default $LAE_SCHEDULER): its workers run the "
                         "jobs instead of --jobs local processes")
    ap.add_argument("--retries", type=int, default=0, help="Dask: more tries of a job that raises (default 0; a "
                    "worker lost mid-job is rerun by the scheduler anyway)")
    a = ap.parse_args(argv)
    if a.phase == "repro":
        return repro(a.jobs, a.threads, a.scheduler)
    root, params = project_root(), load()
    todo = phase_jobs(params, a.phase, a.runs, not a.no_yardsticks)
    t0 = time.perf_counter()
    rows = run_all(params, todo, root / "data", root / "results", a.jobs, a.threads, a.scheduler, a.retries)
    wall = time.perf_counter() - t0
    out = timing_file(root, a.phase)
    scratch = [r["from_scratch_s"] for r in rows]
    save_json(out, {"phase": a.phase, "step": (PHASES + STUDY_PHASES).index(a.phase), "profile": params["profile"],
                    "workers": rows.workers, "threads": a.threads,
                    "wall_s": round(wall, 1), "jobs_s": round(sum(r["wall_s"] for r in rows), 1),
                    # without checkpoints or cached results: the jobs' work, and its wall time on the workers
                    "jobs_from_scratch_s": round(sum(scratch), 1),
                    "from_scratch_makespan_s": round(makespan(scratch, rows.workers), 1),
                    "untimed": sum(r.get("untimed", 0) for r in rows),
                    "jobs": [{**r, "wall_s": round(r["wall_s"], 1)} for r in rows]})
    print(f"{len(rows)} jobs in {wall / 60:.1f} min with {rows.workers} workers × {a.threads} thread(s) "
          f"({sum(r['wall_s'] for r in rows) / 60:.1f} min of jobs); {rel(out)}; `dvc repro` now collects them")


if __name__ == "__main__":
    main()
