"""What every benchmark shares: its result file under results/benchmarks/ with the machine it was measured on.

    from harness import save              # the scripts run as `python benchmarks/<name>.py`: this folder is on sys.path
    save("env.json", {...})               # results/benchmarks/env.json, atomically, with "machine" added

The machine record says what makes a timing comparable: the CPU's model and SIMD flags (AVX2 only, AVX-512,
AVX-512 bf16, AMX: bf16 is native on the last two and emulated elsewhere, `laeutils.device.cpu_record`), the cores,
the threads torch used, and the torch and Python versions. A timing without it cannot be read against another.
"""
from __future__ import annotations

import os
import platform

import torch

from laeutils import io
from laeutils.device import cpu_record
from laeutils.paths import project_root, rel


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
