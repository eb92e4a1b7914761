"""Table II protocol: every reconstructor on the same test slots and the same random sensor masks.

For each sensing ratio ρ and mask seed, slot i gets mask `evaluation_masks(n, shape, ρ, seed)[i]`
(constant over its frames); metrics are computed over the whole test set, then summarised as
mean ± std over the mask seeds. Times are wall-clock seconds for the whole test set.
"""
from __future__ import annotations

import time

import numpy as np

from laeutils.reconstruction.api import Reconstructor, metrics
from laeutils.reconstruction.masks import evaluation_masks

METRICS = ("mse_db2", "mse_unobserved_db2", "rmse_db", "nmse")


def evaluate(rec: Reconstructor, slots_dbm: np.ndarray, ratios, seeds, name: str | None = None,
             p_max_dbm: float | None = None) -> list[dict]:
    """One row per (ρ, seed): the metrics, the total inference time (s) and time per frame (ms)."""
    truth = np.asarray(slots_dbm, np.float32)
    n, _, h, w = truth.shape
    rows = []
    for rho in ratios:
        for seed in seeds:
            row = evaluate_on_masks(rec, truth, evaluation_masks(n, (h, w), rho, seed), name, p_max_dbm)
            rows.append({"method": row.pop("method"), "rho": rho, "seed": seed, **row})
    return rows


def evaluate_on_masks(rec: Reconstructor, slots_dbm: np.ndarray, masks: np.ndarray, name: str | None = None,
                      p_max_dbm: float | None = None) -> dict:
    """Metrics and timing of `rec` on slots [n, T, H, W] with the given masks [n, H, W]."""
    truth = np.asarray(slots_dbm, np.float32)
    observed = np.where(masks[:, None], truth, np.nan).astype(np.float32)
    t0 = time.perf_counter()
    recon = rec.reconstruct(observed, masks)
    elapsed = time.perf_counter() - t0
    return {"method": name or rec.name, **metrics(truth, recon, masks, p_max_dbm), "sensed_fraction": float(masks.mean()),
            "time_s": elapsed, "time_per_frame_ms": 1e3 * elapsed / truth.shape[0] / truth.shape[1]}


def summarise(rows: list[dict]) -> list[dict]:
    """Mean and std over seeds per (method, ρ)."""
    if not rows:
        raise ValueError("summarise needs at least one evaluation row")
    out = []
    keys = sorted({(r["method"], r["rho"]) for r in rows}, key=lambda k: (k[0], -k[1]))
    for method, rho in keys:
        sel = [r for r in rows if r["method"] == method and r["rho"] == rho]
        row = {"method": method, "rho": rho, "n_seeds": len(sel)}
        for k in (*METRICS, *(["above_p_max_frac"] if "above_p_max_frac" in sel[0] else []), "time_s", "time_per_frame_ms"):
            v = np.array([r[k] for r in sel])
            row[k], row[f"{k}_std"] = float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0
        out.append(row)
    return out


def against_reference(batched: Reconstructor, reference: Reconstructor, slots_dbm: np.ndarray, rho: float, seed: int,
                      n_slots: int) -> dict:
    """A fast reconstructor against a slow reference (our batched Kriging against pykrige, frame by frame) on the
    first `n_slots` test slots ([N, T, H, W] dBm) under the evaluation masks of (ρ, seed), both in float64: the
    largest |difference| (dB), each one's time (s), the speed-up and the reference's time extrapolated to the whole
    test set (s)."""
    slots = np.asarray(slots_dbm)
    mask = evaluation_masks(len(slots), slots.shape[-2:], rho, seed)[:n_slots]
    obs = np.where(mask[:, None], slots[:n_slots], np.nan)
    out, secs = {}, {}
    for key, rec in (("batched", batched), ("reference", reference)):
        t0 = time.perf_counter()
        out[key] = rec.reconstruct(obs, mask, dtype=np.float64)
        secs[key] = time.perf_counter() - t0
    return {"rho": rho, "slots": n_slots, "max_abs_diff_db": float(np.abs(out["batched"] - out["reference"]).max()),
            "batched_s": secs["batched"], "pykrige_s": secs["reference"], "speed_up": secs["reference"] / secs["batched"],
            "pykrige_test_set_s (extrapolated)": secs["reference"] * len(slots) / n_slots}
