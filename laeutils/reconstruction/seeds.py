"""Training-seed spread of the learned reconstructors (beyond the paper), and claim checks based on it.

Table II's ± is over mask seeds (where the sensors are); a learned model has a second source of noise, its
training seed (initialisation, training masks, batch order). Each model is trained again with the seeds of
`training_seeds.seeds` (its own section's seed is the main stage's run); every run is evaluated on the same
test masks, and the spread is taken over training seeds of each run's mask-seed mean.
"""
from __future__ import annotations

import copy
import time
from pathlib import Path

import numpy as np
import torch

from laeutils.core.checkpoint import load_checkpoint
from laeutils.core.paths import input_dir
from laeutils.reconstruction import evaluation as E
from laeutils.reconstruction.ae import AEReconstructor, train_ae
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor, train_recmae
from laeutils.reconstruction.recmae_residual import RecMAETPSReconstructor, train_recmae_tps
from laeutils.reconstruction.scaling import metric_levels

# Table II's name of each learned model -> its params section (whose `seed` is the main stage's run), which is
# also the data folder of the main stage's checkpoint
SECTIONS = {"RecMAE": "recmae", RecMAETPSReconstructor.name: "recmae_tps", "AE": "ae"}


def with_seed(params: dict, section: str, seed: int) -> dict:
    """A copy of `params` whose `section` trains with `seed`."""
    p = copy.deepcopy(params)
    p[section]["seed"] = int(seed)
    return p


def train(params: dict, model: str, seed: int, train_maps_dbm: np.ndarray, checkpoint: Path, progress: bool = True,
          device: str | torch.device = "cpu"):
    """Train (or resume) `model` (a key of SECTIONS) with training seed `seed` into `checkpoint`, on `device`."""
    fn = {"recmae": train_recmae, "recmae_tps": train_recmae_tps, "ae": train_ae}[SECTIONS[model]]
    return fn(with_seed(params, SECTIONS[model], seed), train_maps_dbm, checkpoint, progress=progress,
              on_mismatch="restart", device=device)


def reconstructor(params: dict, model: str, checkpoint: Path, device: str | torch.device = "cpu"):
    """The reconstructor of a finished checkpoint of `model`, with Table II's inference settings, on `device`."""
    bs = params["evaluation"]["batch_size"]
    if model == "RecMAE":
        return RecMAEReconstructor.from_checkpoint(checkpoint, r_patch=params["recmae"]["r_patch_inference"],
                                                  patch_draws=params["recmae"]["patch_draws"], batch_size=bs, device=device)
    if model == RecMAETPSReconstructor.name:
        return RecMAETPSReconstructor.from_checkpoint(checkpoint, cell_m=params["grid"]["cell_m"],
                                                      r_patch=params["recmae_tps"]["r_patch_inference"],
                                                      patch_draws=params["recmae_tps"]["patch_draws"], batch_size=bs,
                                                      device=device)
    if model == "AE":
        return AEReconstructor.from_checkpoint(checkpoint, batch_size=bs, device=device)
    raise ValueError(f"model={model!r}: expected one of {list(SECTIONS)}")


def training_seconds(checkpoint: Path) -> float:
    """The whole training time (s) recorded in a checkpoint's history."""
    return float(sum(h["time_s"] for h in load_checkpoint(Path(checkpoint))["history"]))


def check_main_run(model: str, rows: list[dict], table2: dict[float, float], rel_tol: float = 1e-3) -> float:
    """The main stage's run, evaluated here (rows {"rho", "mse_db2"} over mask seeds), must equal its Table II row
    {ρ: MSE dB²}: both see the same masks. -> the largest gap (dB²); RuntimeError above rel_tol × the largest MSE."""
    worst = max(abs(np.mean([r["mse_db2"] for r in rows if r["rho"] == rho]) - v) for rho, v in table2.items())
    if worst > rel_tol * max(table2.values()):
        raise RuntimeError(f"{model}'s main run gives {worst:.4g} dB² away from its Table II row: "
                           "rerun the baselines stage (dvc repro baselines)")
    return float(worst)


def spread(rows: list[dict]) -> list[dict]:
    """rows {"method", "training_seed", "rho", "mask_seed", "mse_db2"} -> per (method, ρ): mean over training seeds
    of the mask-seed means, their std (ddof 1; 0 for one seed), min, max, and the number of training seeds."""
    out = []
    for method in dict.fromkeys(r["method"] for r in rows):
        for rho in sorted({r["rho"] for r in rows if r["method"] == method}, reverse=True):
            per_seed = {}
            for r in rows:
                if r["method"] == method and r["rho"] == rho:
                    per_seed.setdefault(r["training_seed"], []).append(r["mse_db2"])
            means = np.array([np.mean(v) for v in per_seed.values()])
            out.append({"method": method, "rho": rho, "training_seeds": len(means), "mse_db2": float(means.mean()),
                        "training_seed_std": float(means.std(ddof=1)) if len(means) > 1 else 0.0,
                        "min_db2": float(means.min()), "max_db2": float(means.max())})
    return out


def evaluate_run(params: dict, model: str, seed: int, checkpoint: Path, test_maps_dbm: np.ndarray,
                 device: str | torch.device = "cpu") -> list[dict]:
    """One row per (ρ, mask seed) of `model` trained with `seed` (its checkpoint) on the test slots ([N, T, H, W]
    dBm), under Table II's protocol: method, training_seed, rho, mask_seed, mse_db2 (dB²)."""
    ev = params["evaluation"]
    return [{"method": model, "training_seed": seed, "rho": r["rho"], "mask_seed": r["seed"], "mse_db2": r["mse_db2"]}
            for r in E.evaluate(reconstructor(params, model, checkpoint, device), test_maps_dbm, ev["sensing_ratios"],
                                ev["mask_seeds"])]


def all_runs(params: dict, train_maps_dbm: np.ndarray, test_maps_dbm: np.ndarray, data: Path,
             table2: dict, device: str | torch.device = "cpu") -> tuple[list[dict], float, float]:
    """Every (model, training seed) of the study: the main stage's run (data/<section>/checkpoint.pt, checked
    against its row of Table II's metrics `table2`, results/metrics/reconstruction.json) and the extra seeds of
    `training_seeds.seeds` (data/training_seeds/<section>_s<seed>.pt, trained or resumed), each evaluated over the
    evaluation masks; one line printed per run. -> (evaluate_run's rows, the extra runs' recorded training time
    (s), the time (s) trained in this call)."""
    ev, rows, train_s, trained_now_s = params["evaluation"], [], 0.0, 0.0
    for model, section in SECTIONS.items():
        for seed in [params[section]["seed"], *params["training_seeds"]["seeds"]]:
            main = seed == params[section]["seed"]
            ckpt = input_dir(data, section) / "checkpoint.pt" if main else data / "training_seeds" / f"{section}_s{seed}.pt"
            if not main:
                t0 = time.perf_counter()
                train(params, model, seed, train_maps_dbm, ckpt, device=device)
                trained_now_s += time.perf_counter() - t0
                train_s += training_seconds(ckpt)
            got = evaluate_run(params, model, seed, ckpt, test_maps_dbm, device)
            rows += got
            if main:
                check_main_run(model, got, metric_levels(table2, section, ev["sensing_ratios"]))
            print(f"{model:20s} seed {seed}: " + ", ".join(
                f"ρ {rho:.0%} {np.mean([g['mse_db2'] for g in got if g['rho'] == rho]):.3f}" for rho in ev["sensing_ratios"])
                + " dB²")
    return rows, train_s, trained_now_s
