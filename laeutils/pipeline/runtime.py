"""Thread counts, seeds and the device, set explicitly at the top of every notebook; the notebooks' common preamble."""
from __future__ import annotations

import os
import random
import sys
import time
import types
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from laeutils.core import params as P
from laeutils.core.io import save_json
from laeutils.core.paths import rel, resolve_dirs

_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS")


def configure(threads: int, seed: int | None = None) -> dict:
    """Set BLAS/OpenMP/torch thread counts to `threads` and seed python, numpy and torch."""
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads={threads!r} must be an integer >= 1 (a bool is not a thread count)")
    for var in _THREAD_VARS:
        os.environ[var] = str(threads)
    info = {"threads": threads}
    threadpool_limits(threads)  # numpy's and scipy's BLAS and OpenMP pools, already loaded: the env vars come too late
    try:
        import torch

        torch.set_num_threads(threads)
        info["torch_threads"] = torch.get_num_threads()
        if seed is not None:
            torch.manual_seed(seed)
    except ImportError:
        pass
    if seed is not None:
        random.seed(seed)
        np.random.seed(seed)
        info["seed"] = seed
    return info


def pool_threads() -> dict[str, int]:
    """{library: threads} of every BLAS / OpenMP pool loaded in this process (threadpoolctl)."""
    return {f"{p['internal_api']}:{p.get('filepath', '').rsplit('/', 1)[-1]}": p["num_threads"] for p in threadpool_info()}


def threads_for(params: dict) -> int:
    """run.threads, or the LAE_THREADS environment variable where set: an execution setting, not a parameter
    (parallel workers on one machine, e.g. `LAE_THREADS=1 dvc queue start -j 2`, without rerunning the stages)."""
    env = os.environ.get("LAE_THREADS")
    if env is None:
        return params["run"]["threads"]
    if not env.isdigit() or int(env) < 1:
        raise ValueError(f"LAE_THREADS={env!r} must be an integer >= 1 (threads per notebook), or unset for run.threads")
    return int(env)


NOTEBOOK_PARAMETERS = ("profile", "params_path", "out_dir", "data_dir")
_IPYTHON_NAMES = {"In", "Out", "get_ipython", "exit", "quit", "open"}


def check_parameters(namespace: dict, known=NOTEBOOK_PARAMETERS) -> dict:
    """The notebook parameters in `namespace` (a notebook's globals()); an unknown one is an error.

    Papermill injects `-p name value` as a plain assignment, so a typo (`-p profle cpu`) would otherwise
    run silently with the defaults. Modules, functions and IPython's own names are not parameters."""
    unknown = sorted(k for k, v in namespace.items()
                     if not k.startswith("_") and k not in _IPYTHON_NAMES and k not in known
                     and not isinstance(v, (types.ModuleType, type)) and not callable(v))
    if unknown:
        raise ValueError(f"unknown notebook parameter(s) {unknown}: the parameters are {list(known)}")
    return {k: namespace.get(k) for k in known}


@dataclass
class Stage:
    """What `setup` resolved for one notebook run: its parameters, its output folders, the learned models' device
    and when it started. The notebook passes it on (`device=stage.device`, `stage.finish(...)`) instead of a
    module keeping it."""

    params: dict
    results: Path
    data: Path
    device: Any = "cpu"  # torch.device of training and the learned reconstructors (run.device, or LAE_DEVICE)
    started: float = field(default_factory=time.perf_counter)  # time.perf_counter() at setup (s)

    def finish(self, name: str, **kwargs) -> dict:
        """`finish(self, name, **kwargs)`: the notebook's last cell."""
        return finish(self, name, **kwargs)


def setup(namespace: dict, seed_section: str | None = None, extra: tuple[str, ...] = ()) -> Stage:
    """The notebooks' preamble: check the papermill parameters, load and validate the parameters, set
    threads and seeds (from `seed_section`'s `seed`, or dataset.seed) and the learned models' device
    (run.device, or LAE_DEVICE), and resolve the output folders.
    extra: the notebook's own parameters besides NOTEBOOK_PARAMETERS (notebook 07: `run`).

    -> the Stage (params, results dir, data dir, device, start time)."""
    from laeutils.core import device  # torch and matplotlib: after the thread count is set (configure)
    from laeutils.reporting import plots

    p = check_parameters(namespace, NOTEBOOK_PARAMETERS + tuple(extra))
    _relative_warnings()
    started = time.perf_counter()
    params = P.load(p["params_path"], p["profile"])
    seed = params[seed_section]["seed"] if seed_section else params["dataset"]["seed"]
    configure(threads_for(params), seed=seed)
    on = device.device_for(params)
    plots.setup()
    results, data = resolve_dirs(p["out_dir"], p["data_dir"])
    return Stage(params, results, data, on, started)


def finish(stage: Stage, name: str, training_s: float = 0.0, training_this_run_s: float = 0.0, cache=None,
           folder: str = "timings", training_threads: int | None = None) -> dict:
    """The notebook's last cell: write its wall time (s, since `setup`) to <results>/<folder>/<name>.json (the
    studies: folder="studies/timings").

    training_threads: the threads the training ran with where it ran apart (a planner run trained by the pool,
    `laeutils.pipeline.pool`); `threads` is the notebook's own.
    training_s: the model's whole training time (the checkpoint's history); training_this_run_s: the part
    spent in this run (less when training resumed from a checkpoint). cache: a result cache with `reused_s`
    (seconds its reused results took when computed), `reused_untimed` (reused results of unknown cost) and
    `shipped_hits` (reused results read from checkpoints/, recorded here: a fresh clone reads them there, a rerun
    from data/).
    from_scratch_s estimates the stage without any checkpoint or cache: wall_s − training_this_run_s +
    training_s + reused_s (an underestimate while reused_untimed > 0, recorded beside it)."""
    if not isinstance(stage, Stage):
        raise TypeError(f"stage={stage!r} must be the Stage that runtime.setup() returned")
    p = stage.params
    wall = time.perf_counter() - stage.started
    reused = cache.reused_s if cache is not None else 0.0
    torch = sys.modules.get("torch")  # the threads torch really used (a notebook may reconfigure them)
    out = {"stage": name, "profile": p["profile"], "threads": torch.get_num_threads() if torch else threads_for(p),
           "device": str(stage.device),
           "wall_s": round(wall, 1),
           "training_s": round(training_s, 1), "training_this_run_s": round(training_this_run_s, 1),
           "from_scratch_s": round(wall - training_this_run_s + training_s + reused, 1)}
    if training_threads is not None:
        out["training_threads"] = training_threads
    if cache is not None:
        out.update(cache_reused_s=round(reused, 1), cache_reused_untimed=cache.reused_untimed,
                   cache_shipped_hits=getattr(cache, "shipped_hits", 0))
    path = Path(stage.results) / folder / f"{name}.json"
    save_json(path, out)
    return StageRecord(out, timing_file=rel(path))


class StageRecord(dict):
    """What runtime.finish wrote to the stage's timing file. The notebook's last cell shows it as one line without
    its times, which differ from run to run (`01_channel_model: done, cpu profile, 2 threads; wall time in
    results/timings/01_channel_model.json`), not as a dict."""

    def __str__(self) -> str:
        return (f"{self['stage']}: done, {self['profile']} profile, {self['threads']} threads; wall time in "
                f"{self.get('timing_file', 'results/timings/' + self['stage'] + '.json')}")

    def _repr_pretty_(self, printer, cycle) -> None:
        printer.text(str(self))


def _relative_warnings() -> None:
    """Warnings name their source file relative to the project root (no machine paths in executed notebooks)."""
    def fmt(message, category, filename, lineno, line=None):
        return f"{rel(filename)}:{lineno}: {category.__name__}: {message}\n"

    warnings.formatwarning = fmt
