"""Thread counts and seeds, set explicitly at the top of every notebook."""
from __future__ import annotations

import os
import random

import numpy as np

_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS")


def configure(threads: int, seed: int | None = None) -> dict:
    """Set BLAS/OpenMP/torch thread counts to `threads` and seed python, numpy and torch."""
    if not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads={threads!r} must be an integer >= 1")
    for var in _THREAD_VARS:
        os.environ[var] = str(threads)
    info = {"threads": threads}
    try:
        from threadpoolctl import threadpool_limits  # optional; present with scipy stacks

        threadpool_limits(threads)
    except ImportError:
        pass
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
