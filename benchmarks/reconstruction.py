"""Reconstruction speed, one run: at every sensing ratio of `evaluation.sensing_ratios`, the batched
kriging solver on the whole test set (with its time split into the variogram fit and the kriging solve)
and pykrige frame by frame on a subset of slots (extrapolated to the test set, and labelled so); and
RecMAE / AE inference throughput (frames per second) at the configured thread count.

    .venv/bin/python benchmarks/reconstruction.py [--slots 4] [--rho 0.1 0.05 0.03]

Needs the pipeline's data (data/dataset, data/recmae, data/ae). Prints the figures and writes
results/benchmarks/reconstruction.json. Not part of the tests.
"""
from __future__ import annotations

import json
import platform
import time

import numpy as np
import torch
from harness import parser, save, setup, split

from laeutils.reconstruction.ae import AEReconstructor
from laeutils.reconstruction.api import cell_centres_xy
from laeutils.reconstruction.kriging import (
    KrigingReconstructor,
    PyKrigeReconstructor,
    fit_exponential_variogram,
    krige_slot,
)
from laeutils.reconstruction.masks import evaluation_masks
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor


def timed(rec, obs, mask, repeats=1):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = rec.reconstruct(obs, mask, dtype=np.float64)
        best = min(best, time.perf_counter() - t0)
    return out, best


def kriging_profile(rec: KrigingReconstructor, obs: np.ndarray, mask: np.ndarray) -> dict:
    """Seconds spent fitting variograms vs solving the kriging systems over all slots (the reconstructor's own
    steps, as KrigingReconstructor._solve runs them). obs [B, T, H, W] dBm (NaN unsensed), mask [B, H, W]."""
    grid = cell_centres_xy(mask.shape[-2:], rec.cell_m)
    fit_s = solve_s = 0.0
    for s in range(len(mask)):
        idx = np.flatnonzero(mask[s].ravel())
        z = obs[s].reshape(obs.shape[1], -1)[:, idx].astype(np.float64)
        t0 = time.perf_counter()
        vp = fit_exponential_variogram(grid[idx], z, rec._max_range(grid))
        t1 = time.perf_counter()
        krige_slot(grid[idx], z, grid, vp)
        fit_s, solve_s = fit_s + t1 - t0, solve_s + time.perf_counter() - t1
    return {"variogram_fit_s": fit_s, "kriging_solve_s": solve_s, "fit_share": fit_s / (fit_s + solve_s)}


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--slots", type=int, default=4, help="test slots to time pykrige on (it is slow)")
    ap.add_argument("--rho", type=float, nargs="+", default=None, help="sensing ratios (default: evaluation.sensing_ratios)")
    ap.add_argument("--nn-slots", type=int, default=64, help="test slots for the RecMAE/AE throughput")
    args = ap.parse_args(argv)
    params, root = setup(args, seed=None)
    test = split(root, "test")
    slots = np.asarray(test.slots)
    cell, bs = params["grid"]["cell_m"], params["evaluation"]["batch_size"]
    rhos = args.rho or params["evaluation"]["sensing_ratios"]
    out = {"threads": args.threads, "torch_threads": torch.get_num_threads(), "cpu": platform.processor(),
           "profile": params["profile"], "rho": rhos, "test_slots": len(slots)}
    for rho in rhos:
        mask_all = evaluation_masks(len(slots), slots.shape[-2:], rho, 0)
        obs_all = np.where(mask_all[:, None], slots, np.nan)
        _, t_all = timed(KrigingReconstructor(cell), obs_all, mask_all)
        mask, obs = mask_all[: args.slots], obs_all[: args.slots]
        fast, t_fast = timed(KrigingReconstructor(cell), obs, mask, repeats=3)
        ref, t_ref = timed(PyKrigeReconstructor(cell), obs, mask)
        frames = mask.shape[0] * slots.shape[1]
        out[f"kriging_rho_{round(rho * 100)}"] = {
            "sensors_per_frame": int(mask[0].sum()), "batched_test_set_s": t_all,
            **{f"batched_test_set_{k}": v for k, v in kriging_profile(KrigingReconstructor(cell), obs_all, mask_all).items()},
            "subset_slots": args.slots, "batched_subset_s": t_fast, "pykrige_subset_s": t_ref, "speed_up": t_ref / t_fast,
            "pykrige_test_set_s (extrapolated from the subset)": t_ref / args.slots * len(slots),
            "max_abs_diff_db": float(np.abs(fast - ref).max()),
            "batched_frames_per_s": frames / t_fast, "pykrige_frames_per_s": frames / t_ref}
        print(f"rho {rho}:", json.dumps(out[f"kriging_rho_{round(rho * 100)}"]))

    n = min(args.nn_slots, len(slots))
    mask = evaluation_masks(len(slots), slots.shape[-2:], min(rhos), 0)[:n]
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
    save("reconstruction.json", out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
