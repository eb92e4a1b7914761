"""Where the learned reconstructors run: `run.device` (or LAE_DEVICE) and each training section's `precision`.

    resolve(setting)          'auto' -> 'cuda' when a GPU is visible, else 'cpu'; 'cuda' without one is an error
    device_for(params)        LAE_DEVICE where set, else run.device, resolved
    OnDevice(model, device, precision)
                              calls `model` on the device, under bf16 autocast per forward where asked;
                              tensors go in on the device and come back on the CPU (float32)
    native_bf16()             does this CPU compute bf16 natively (AVX-512 bf16 or AMX)?

bf16 on a CPU without native bf16 (AVX2 only) is emulated, about 18x slower than fp32 for our models
(docs/parameters.md): OnDevice warns once per process, naming the precision setting, and goes on.

The data, masks and random draws stay on the CPU (torch.Generator on the CPU), so a run draws the same
masks on any device; only the model's forward runs on the device. Autocast is entered per forward call,
never around a whole training loop: the bf16 copies of the weights are cached until the outermost region
exits, so one region around the loop trains on the initial weights (benchmarks/reconstruction_training.py).
There is no process-wide device: `runtime.setup` resolves it into the notebook's Stage (stage.device), and
training (`training.fit(device=...)`) and the learned reconstructors (`device=`) take it as an argument,
the CPU by default. The planners' networks stay on the CPU (they are small); their reward reconstructor runs
on `device_for(params)` (`planning.rewards.make_env`).
"""
from __future__ import annotations

import contextlib
import functools
import os
import warnings
from pathlib import Path

import torch

DEVICES = ("auto", "cpu", "cuda")
PRECISIONS = ("fp32", "bf16")


def resolve(setting: str) -> torch.device:
    """The torch device of a `run.device` value."""
    if setting not in DEVICES:
        raise ValueError(f"device={setting!r} must be one of {list(DEVICES)}")
    if setting == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if setting == "cuda" and not torch.cuda.is_available():
        raise RuntimeError("device='cuda' but torch sees no GPU (torch.cuda.is_available() is False): "
                           "set run.device to 'auto' or 'cpu', or LAE_DEVICE=cpu")
    return torch.device(setting)


def device_for(params: dict) -> torch.device:
    """LAE_DEVICE where set (an execution setting, as LAE_THREADS), else run.device; resolved."""
    env = os.environ.get("LAE_DEVICE")
    if env is not None and env not in DEVICES:
        raise ValueError(f"LAE_DEVICE={env!r} must be one of {list(DEVICES)}, or unset for run.device")
    return resolve(env if env is not None else params["run"]["device"])


def _map(obj, fn):
    if isinstance(obj, torch.Tensor):
        return fn(obj)
    if isinstance(obj, (tuple, list)):
        return type(obj)(_map(o, fn) for o in obj)
    if isinstance(obj, dict):
        return {k: _map(v, fn) for k, v in obj.items()}
    return obj


def _to_cpu(t: torch.Tensor) -> torch.Tensor:
    t = t.to("cpu")
    return t.float() if t.is_floating_point() else t


@contextlib.contextmanager
def without_mha_fastpath():
    """Inference through nn.TransformerEncoderLayer's regular path (scaled_dot_product_attention), not its
    fused inference fast path: on this CPU the fast path is ~1.5-2x slower at batch >= 8 and faster at
    batch 1 (benchmarks/planning_speed.py), and the two round differently (~1e-6), so one path for every
    batch size keeps a reconstruction independent of the batch it is in."""
    before = torch.backends.mha.get_fastpath_enabled()
    torch.backends.mha.set_fastpath_enabled(False)
    try:
        yield
    finally:
        torch.backends.mha.set_fastpath_enabled(before)


@functools.cache
def native_bf16(cpuinfo: str = "/proc/cpuinfo") -> bool:
    """Does this CPU compute bf16 natively (AVX-512 bf16 or AMX)? False where `cpuinfo` is missing."""
    info = Path(cpuinfo)
    flags = info.read_text() if info.is_file() else ""
    return "avx512_bf16" in flags or "amx_bf16" in flags


SIMD_FLAGS = ("avx2", "avx512f", "avx512_bf16", "amx_bf16", "amx_tile")  # what decides a float kernel's speed here


@functools.cache
def cpu_record(cpuinfo: str = "/proc/cpuinfo") -> dict:
    """This CPU for a timing's record: {"model": /proc/cpuinfo's model name, "simd": which of SIMD_FLAGS it has}
    (AVX2 only, AVX-512, AVX-512 bf16, AMX: bf16 is native on the last two and emulated elsewhere)."""
    info = Path(cpuinfo)
    text = info.read_text() if info.is_file() else ""
    model = next((ln.split(":", 1)[1].strip() for ln in text.splitlines() if ln.startswith("model name")), "unknown")
    flags = set(next((ln.split(":", 1)[1].split() for ln in text.splitlines() if ln.startswith("flags")), []))
    return {"model": model, "simd": [f for f in SIMD_FLAGS if f in flags]}


@functools.cache
def _warn_emulated_bf16() -> None:
    warnings.warn("precision='bf16' on a CPU without native bf16 (no avx512_bf16 or amx_bf16 in /proc/cpuinfo): "
                  "torch emulates it, about 18x slower than fp32 here; set the training section's precision: fp32",
                  RuntimeWarning, stacklevel=3)


class OnDevice:
    """`model` moved to `device` (in place), called there: OnDevice(m, d, p)(x, ...) == m(x, ...) with the
    tensor arguments on `d`, under torch.autocast(bf16) when p == 'bf16', and the outputs back on the CPU
    in float32. Attributes are the model's (runner.patch is model.patch). On the CPU in fp32 it is the
    model's own call, bit for bit."""

    def __init__(self, model: torch.nn.Module, device: str | torch.device = "cpu", precision: str = "fp32"):
        if precision not in PRECISIONS:
            raise ValueError(f"precision={precision!r} must be one of {list(PRECISIONS)}")
        self.model, self.device, self.precision = model, torch.device(device), precision
        if precision == "bf16" and self.device.type == "cpu" and not native_bf16():
            _warn_emulated_bf16()
        model.to(self.device)

    def __call__(self, *args, **kwargs):
        dev = self.device
        args, kwargs = _map(args, lambda t: t.to(dev)), _map(kwargs, lambda t: t.to(dev))
        with torch.autocast(dev.type, dtype=torch.bfloat16, enabled=self.precision == "bf16"):
            out = self.model(*args, **kwargs)
        return _map(out, _to_cpu)

    def __getattr__(self, name):
        return getattr(self.model, name)
