"""What every benchmark shares: its command line, threads, parameters and data, and its result file under
results/benchmarks/ with the machine it was measured on. No benchmark imports another; each imports this.

    from harness import parser, setup, split, save, timed   # run as `python benchmarks/<name>.py`: this folder is
                                                            # on sys.path
    ap = parser(__doc__)                  # the docstring's first paragraph, and --threads
    args = ap.parse_args(argv)
    params, root = setup(args)            # params.yaml, the project root; threads (and seeds) set
    test = split(root, "test", params)    # data/dataset's test split, checked against the parameters
    save("env.json", {...})               # results/benchmarks/env.json, atomically, with "machine" added

The machine record says what makes a timing comparable: the CPU's model and SIMD flags (AVX2 only, AVX-512,
AVX-512 bf16, AMX: bf16 is native on the last two and emulated elsewhere, `laeutils.core.device.cpu_record`), the cores,
the threads torch used, and the torch and Python versions. A timing without it cannot be read against another.
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import time
from pathlib import Path

import torch

from laeutils.core import io
from laeutils.core import params as P
from laeutils.core.device import cpu_record
from laeutils.core.paths import project_root, rel
from laeutils.pipeline import runtime
from laeutils.world import dataset as D


def parser(doc: str, threads: int | None = None) -> argparse.ArgumentParser:
    """A benchmark's command line: the first paragraph of its docstring, and --threads (default `threads`, else
    the profile's run.threads or LAE_THREADS: `runtime.threads_for`)."""
    ap = argparse.ArgumentParser(description=" ".join(doc.strip().split("\n\n")[0].split()))
    ap.add_argument("--threads", type=int, default=threads,
                    help=f"torch / BLAS threads (default: {threads or 'run.threads of params.yaml'})")
    return ap


def setup(args: argparse.Namespace | None = None, seed: int | None = 0) -> tuple[dict, Path]:
    """(the parameters of params.yaml, the project root), after setting the thread count (args.threads, default
    `runtime.threads_for`) and, unless `seed` is None, the seeds; args.threads is set to the count used."""
    params = P.load()
    threads = getattr(args, "threads", None) or runtime.threads_for(params)
    if args is not None:
        args.threads = threads
    runtime.configure(threads, seed=seed)
    return params, project_root()


def split(root: Path, name: str, params: dict | None = None) -> D.Split:
    """The split `name` ("train" or "test") of the pipeline's data/dataset, its files' sha256 verified and, with
    `params`, its generating parameters checked against them."""
    return D.load_split(Path(root) / "data" / "dataset", name, params)


def timed(cmd: list[str], cwd: Path) -> tuple[int, float]:
    """(exit status, wall seconds) of a command run in `cwd`."""
    t0 = time.perf_counter()
    rc = subprocess.call(cmd, cwd=cwd)
    return rc, time.perf_counter() - t0


def machine() -> dict:
    """{"cpu": {"model", "simd"}, "cores", "torch_threads", "torch", "python"} of this process."""
    return {"cpu": cpu_record(), "cores": os.cpu_count(), "torch_threads": torch.get_num_threads(),
            "torch": torch.__version__, "python": platform.python_version()}


def save(name: str, out: dict, root=None) -> dict:
    """out with "machine" (this machine, unless out already records one) written to <root>/results/benchmarks/<name>
    (root: the project's by default)."""
    out = {**out, "machine": out.get("machine") or machine()}
    path = (root or project_root()) / "results" / "benchmarks" / name
    io.save_json(path, out)
    print(f"wrote {rel(path)}")
    return out
