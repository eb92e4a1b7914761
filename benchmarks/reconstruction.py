"""Reconstruction speed, one run: pykrige frame by frame vs the batched kriging solver on the same
slots, and RecMAE / AE inference throughput (frames per second) at the configured thread count.

    .venv/bin/python benchmarks/reconstruction.py [--slots 4] [--rho 0.03]

Needs the pipeline's data (data/dataset, data/recmae, data/ae). Prints the figures and writes
results/benchmarks/reconstruction.json. Not part of the tests.
"""
from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np
import torch

from laeutils import io, params as P, runtime
from laeutils.world import dataset as D
from laeutils.reconstruction.ae import AEReconstructor
from laeutils.reconstruction.kriging import KrigingReconstructor, PyKrigeReconstructor
from laeutils.reconstruction.masks import evaluation_masks
from laeutils.paths import project_root
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor


def timed(rec, obs, mask, repeats=1):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = rec.reconstruct(obs, mask, dtype=np.float64)
        best = min(best, time.perf_counter() - t0)
    return out, best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slots", type=int, default=4, help="test slots to time pykrige on (it is slow)")
    ap.add_argument("--rho", type=float, default=0.03, help="sensing ratio")
    ap.add_argument("--nn-slots", type=int, default=64, help="test slots for the RecMAE/AE throughput")
    args = ap.parse_args(argv)
    root = project_root()
    params = P.load()
    runtime.configure(params["run"]["threads"])
    test = D.load_split(root / "data" / "dataset", "test")
    slots = np.asarray(test.slots)
    cell, bs = params["grid"]["cell_m"], params["evaluation"]["batch_size"]
    out = {"threads": params["run"]["threads"], "torch_threads": torch.get_num_threads(), "cpu": platform.processor(),
           "profile": params["profile"], "rho": args.rho}

    mask = evaluation_masks(len(slots), slots.shape[-2:], args.rho, 0)[: args.slots]
    obs = np.where(mask[:, None], slots[: args.slots], np.nan)
    fast, t_fast = timed(KrigingReconstructor(cell), obs, mask, repeats=3)
    ref, t_ref = timed(PyKrigeReconstructor(cell), obs, mask)
    frames = mask.shape[0] * slots.shape[1]
    out["kriging"] = {"slots": args.slots, "frames": frames, "batched_s": t_fast, "pykrige_s": t_ref,
                      "speed_up": t_ref / t_fast, "max_abs_diff_db": float(np.abs(fast - ref).max()),
                      "batched_frames_per_s": frames / t_fast, "pykrige_frames_per_s": frames / t_ref}

    n = min(args.nn_slots, len(slots))
    mask = evaluation_masks(len(slots), slots.shape[-2:], args.rho, 0)[:n]
    obs = np.where(mask[:, None], slots[:n], np.nan)
    for name, path, cls, kw in (("recmae", "recmae", RecMAEReconstructor, {"r_patch": params["recmae"]["r_patch_inference"]}),
                                ("ae", "ae", AEReconstructor, {})):
        ckpt = root / "data" / path / "checkpoint.pt"
        if not ckpt.exists():
            out[name] = f"no checkpoint at {ckpt.relative_to(root)}: run dvc repro first"
            continue
        rec = cls.from_checkpoint(ckpt, batch_size=bs, **kw)
        _, t = timed(rec, obs, mask, repeats=2)
        out[name] = {"slots": n, "frames": n * slots.shape[1], "seconds": t, "frames_per_s": n * slots.shape[1] / t,
                     "batch_size": bs}
    io.save_json(root / "results" / "benchmarks" / "reconstruction.json", out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
