"""What one process computes for the cross-family comparison (`compare.py` runs it natively, held to AVX2 kernels
by environment variables, and under `qemu-x86_64 -cpu Haswell`).

    python -m studies.cross_family_qemu.probe OUT_DIR

Writes to OUT_DIR: `cpu.json` (the SIMD features numpy and torch dispatch on, as this process sees them) and one
`.npy` per computation, each a result the pipeline computes the same way:
- `maps.npy`: the first test episode of the cpu profile's dataset (float32 dBm [n_T, T_i, H, W]; notebook 02);
- `recmae.npy`: the shipped Table II RecMAE's deterministic reconstruction (no inference patch mask, the planning
  reward's setting) of that episode's first two slots at ρ = 3 % (float32 dBm [2, T_i, H, W]; notebooks 04–08);
- `kriging.npy`, `tps.npy`: the batched Kriging and the thin-plate spline of the same input (notebook 04);
- `op_<name>.npy`: the torch operators the models are made of (OPS), on fixed random inputs: matmuls, the
  attention, the planners' convolution, the activations and the normalisation.
One thread throughout, as the pool's workers run.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import torch

from laeutils.core.params import load
from laeutils.core.paths import project_root
from laeutils.reconstruction.interpolators import TPSReconstructor
from laeutils.reconstruction.kriging import KrigingReconstructor
from laeutils.reconstruction.masks import evaluation_masks
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor
from laeutils.world.dataset import EpisodeGenerator, episode_seed

SLOTS = 2  # slots of the episode reconstructed (each a [T_i, H, W] sample)
RHO = 0.03  # the sparsest sensing ratio of Table II


def ops() -> dict:
    """name -> the output of one torch operator on fixed inputs (float32)."""
    g = torch.Generator().manual_seed(0)
    x, w = torch.randn(2, 512, 64, generator=g), torch.randn(64, 256, generator=g)
    q, img = torch.randn(2, 4, 512, 16, generator=g), torch.randn(2, 8, 64, 64, generator=g)
    conv, ln = torch.nn.Conv2d(8, 16, 3, padding=1), torch.nn.LayerNorm(64)
    with torch.no_grad():
        for p in conv.parameters():
            p.copy_(torch.randn(p.shape, generator=g))
        return {"matmul": x @ w, "bmm": torch.bmm(x, x.transpose(1, 2)), "conv2d": conv(img),
                "sdpa": torch.nn.functional.scaled_dot_product_attention(q, q, q), "softmax": torch.softmax(x, -1),
                "gelu": torch.nn.functional.gelu(x), "exp": torch.exp(x), "layernorm": ln(x)}


def cpu_seen() -> dict:
    """The SIMD features this process's numpy and torch dispatch on."""
    from numpy._core._multiarray_umath import __cpu_features__ as np_features

    return {"numpy": sorted(k for k, v in np_features.items() if v and k.startswith(("AVX", "FMA"))),
            "torch": torch.backends.cpu.get_cpu_capability()}


def compute(out: Path) -> None:
    torch.set_num_threads(1)
    params = load(project_root() / "params.yaml", profile="cpu")
    params["run"]["threads"] = 1
    maps, _, _ = EpisodeGenerator(params)(episode_seed(params["dataset"]["seed"], "test", 0))
    episode = maps[:SLOTS]
    mask = evaluation_masks(SLOTS, episode.shape[-2:], RHO, 0)[:, None].repeat(episode.shape[1], axis=1)
    observed = np.where(mask, episode, np.nan)
    recmae = RecMAEReconstructor.from_checkpoint(project_root() / "checkpoints" / "recmae" / "checkpoint.pt",
                                                 r_patch=0.0, patch_draws=1, batch_size=SLOTS)
    out.mkdir(parents=True, exist_ok=True)
    results = {"maps": maps, "recmae": recmae.reconstruct(observed, mask),
               "kriging": KrigingReconstructor.from_params(params).reconstruct(observed, mask),
               "tps": TPSReconstructor.from_params(params).reconstruct(observed, mask),
               **{f"op_{name}": t.numpy() for name, t in ops().items()}}
    for name, array in results.items():
        np.save(out / f"{name}.npy", np.ascontiguousarray(array))
    (out / "cpu.json").write_text(json.dumps(cpu_seen()))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: python -m studies.cross_family_qemu.probe OUT_DIR")
    compute(Path(sys.argv[1]))
