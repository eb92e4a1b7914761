"""RecMAE's compute scaling (beyond the paper): test MSE against training epochs, and a power law per width and ρ.

One training run per (width D, budget E epochs), each with its own warm-up and cosine decay to 0 over its
E epochs (`recmae_scaling` in params.yaml; architecture and optimiser otherwise the `recmae` section's), so a
point is what a run of that budget reaches, not a snapshot of a longer run.

The fit (ours): log MSE = log a − b · log E by least squares on the budgets E ≥ fit_from_epochs. Uncertainty:
a parametric bootstrap of (log a, b) from the fit's covariance; the band is the 2.5–97.5 % quantiles of the
fitted curve. A pure power law falls to 0 as E grows, so far beyond the measured budgets it is optimistic, and
the band covers the fit's parameter uncertainty only, not a change of regime: an extrapolation, labelled so.
The main RecMAE run (Table II) is trained by the same recipe at a budget the fit has not seen, so it tests the
extrapolation (`held_out`).
"""
from __future__ import annotations

import copy
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from laeutils.core import shipped
from laeutils.core.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from laeutils.core.paths import rel
from laeutils.reconstruction import evaluation as E
from laeutils.reconstruction.learned import Normaliser
from laeutils.reconstruction.recmae import model_config
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor, train_recmae
from laeutils.reconstruction.training import TrainConfig


def warmup_epochs(epochs: int, fraction: float) -> int:
    """Warm-up of a run of `epochs`: round(fraction · epochs), at least 1 and at most epochs − 1."""
    return min(epochs - 1, max(1, round(fraction * epochs)))


def run_params(params: dict, embed_dim: int, epochs: int) -> dict:
    """The parameters of one scaling run: the recmae section with width D, E epochs and its own warm-up."""
    sc = params["recmae_scaling"]
    p = copy.deepcopy(params)
    p["recmae"].update(embed_dim=int(embed_dim), epochs=int(epochs), seed=sc["seed"],
                       warmup_epochs=warmup_epochs(int(epochs), sc["warmup_fraction"]),
                       checkpoint_every=max(1, min(p["recmae"]["checkpoint_every"], int(epochs))))
    return p


def checkpoint_path(folder: Path, embed_dim: int, epochs: int) -> Path:
    return Path(folder) / f"d{embed_dim}_e{epochs}.pt"


def train_run(params: dict, train_maps_dbm: np.ndarray, folder: Path, embed_dim: int, epochs: int,
              progress: bool = True, device: str | torch.device = "cpu", stop_after_epochs: int | None = None):
    """Train (or resume) one scaling run into folder/d{D}_e{E}.pt, on `device`. -> (model, normaliser, history)."""
    return train_recmae(run_params(params, embed_dim, epochs), train_maps_dbm,
                        checkpoint_path(folder, embed_dim, epochs), progress=progress, on_mismatch="restart",
                        device=device, stop_after_epochs=stop_after_epochs)


def load_history(folder: Path, embed_dim: int, epochs: int) -> list[dict]:
    """The per-epoch history of the run folder/d{D}_e{E}.pt (its checkpoint, verified)."""
    return load_checkpoint(checkpoint_path(folder, embed_dim, epochs))["history"]


def snapshot_path(folder: Path, embed_dim: int, epochs: int, at: int) -> Path:
    return Path(folder) / f"d{embed_dim}_e{epochs}_at{at}.pt"


def _snapshot_mismatch(state: dict, run: str, at: int, expected: dict) -> str | None:
    """Why a shipped file is not the snapshot at epoch `at` of the run named `run`, trained with `expected`
    ({"config": TrainConfig dict, "model": model config, "normaliser": {...}}), or None when it is."""
    if state.get("snapshot_of") != run or state.get("epoch") != at:
        return f"a snapshot of {state.get('snapshot_of')!r} at epoch {state.get('epoch')}, not of {run!r} at {at}"
    meta = state.get("meta", {})
    return shipped.reason(shipped.differing(state.get("config", {}), expected["config"], "config")
                          + shipped.differing({k: meta.get(k) for k in ("model", "normaliser")},
                                              {k: expected[k] for k in ("model", "normaliser")}, "meta"))


def train_long_run(params: dict, train_maps_dbm: np.ndarray, folder: Path, embed_dim: int, epochs: int,
                   snapshots: list[int], progress: bool = True, device: str | torch.device = "cpu") -> list[Path]:
    """The long run of the study: one E-epoch schedule (warm-up and cosine decay over all E epochs, as every
    scaling run), its weights snapshot on the way at each epoch of `snapshots` (folder/d{D}_e{E}_at{a}.pt: no
    optimiser state, `snapshot_of` naming the run). A snapshot is where this schedule stands at epoch a, its
    learning rate not yet decayed: not what a finished a-epoch schedule reaches. Resumes from the run's
    checkpoint; a snapshot the checkpoint has already passed cannot be rebuilt and raises.
    -> the snapshot paths, then the final checkpoint's."""
    bad = [a for a in snapshots if not 1 <= a < epochs]
    if bad:
        raise ValueError(f"snapshots = {list(snapshots)}: each must be an epoch in [1, {epochs}) of the {epochs}-epoch run")
    rp = run_params(params, embed_dim, epochs)
    norm = Normaliser.fit(train_maps_dbm)
    expected = {"config": asdict(TrainConfig.of(rp["recmae"])), "model": model_config(rp),
                "normaliser": {"mean_dbm": norm.mean_dbm, "std_db": norm.std_db}}
    final = checkpoint_path(folder, embed_dim, epochs)
    out = [snapshot_path(folder, embed_dim, epochs, at) for at in sorted(snapshots)]
    for at, snap in zip(sorted(snapshots), out):
        if shipped.adopt(snap, lambda s, at=at: _snapshot_mismatch(s, final.name, at, expected)) or snap.exists():
            continue
        done = load_checkpoint(final)["epoch"] if final.exists() else 0
        if done > at:
            raise CheckpointError(f"{rel(final)} holds epoch {done}, past the snapshot at epoch {at} that {snap.name} "
                                  f"should hold: delete {final.name} to train the run again")
        if done < at:
            train_run(params, train_maps_dbm, folder, embed_dim, epochs, progress, device, stop_after_epochs=at)
        state = load_checkpoint(final)
        if state["epoch"] != at:  # train_run adopted a shipped finished run whose snapshot is not shipped
            raise CheckpointError(f"{rel(final)} holds epoch {state['epoch']}, not {at}: {snap.name} is missing")
        save_checkpoint(snap, {k: v for k, v in state.items() if k not in ("optimizer", "sha256")}
                        | {"snapshot_of": final.name})
    train_run(params, train_maps_dbm, folder, embed_dim, epochs, progress, device)
    return out + [final]


def _reconstructor(params: dict, device, model=None, norm=None, checkpoint: Path | None = None) -> RecMAEReconstructor:
    """A scaling run's RecMAE (given, or from its checkpoint) with the recmae section's inference settings."""
    rm, ev = params["recmae"], params["evaluation"]
    kw = dict(r_patch=rm["r_patch_inference"], patch_draws=rm["patch_draws"], batch_size=ev["batch_size"], device=device)
    return RecMAEReconstructor.from_checkpoint(checkpoint, **kw) if checkpoint else RecMAEReconstructor(model, norm, **kw)


def _test_mse(params: dict, rec, test_maps_dbm: np.ndarray) -> list[dict]:
    """[{"rho", "mse_db2", "mse_db2_std", ...}]: the test MSE at each sensing ratio over the evaluation's mask seeds."""
    ev = params["evaluation"]
    return E.summarise(E.evaluate(rec, test_maps_dbm, ev["sensing_ratios"], ev["mask_seeds"]))


def study_runs(params: dict, train_maps_dbm: np.ndarray, test_maps_dbm: np.ndarray, folder: Path,
               device: str | torch.device = "cpu") -> tuple[list[dict], float, float]:
    """Every (width D, budget E) run of the study, trained or resumed (a finished checkpoint is reused) and
    evaluated; one line printed per run. -> (rows {"embed_dim", "epochs", "rho", "mse_db2", "mse_db2_std",
    "params_m", "train_s"}, the runs' recorded training time (s), the time (s) trained in this call)."""
    sc, rows, train_s, trained_now_s = params["recmae_scaling"], [], 0.0, 0.0
    for d in sc["embed_dims"]:
        for e in sc["epochs"]:
            t0 = time.perf_counter()
            model, norm, history = train_run(params, train_maps_dbm, folder, d, e, device=device)
            trained_now_s += time.perf_counter() - t0
            secs = sum(h["time_s"] for h in history)
            train_s += secs
            got = _test_mse(params, _reconstructor(params, device, model, norm), test_maps_dbm)
            params_m = sum(q.numel() for q in model.parameters()) / 1e6
            rows += [{"embed_dim": d, "epochs": e, "rho": r["rho"], "mse_db2": r["mse_db2"], "mse_db2_std": r["mse_db2_std"],
                      "params_m": params_m, "train_s": secs} for r in got]
            print(f"D {d:4d}, {e:5d} epochs ({secs / 60:5.1f} min): "
                  + ", ".join(f"ρ {r['rho']:.0%} {r['mse_db2']:.3f}" for r in got) + " dB²")
    return rows, train_s, trained_now_s


def long_run(params: dict, train_maps_dbm: np.ndarray, test_maps_dbm: np.ndarray, folder: Path,
             device: str | torch.device = "cpu") -> tuple[list[dict], float, float]:
    """The study's long run (recmae_scaling.long_run_epochs at recmae.embed_dim; null: none) trained or resumed,
    its snapshots and final checkpoint evaluated. -> (long_run_rows, its recorded training time (s), the time (s)
    trained in this call); ([], 0, 0) without a long run."""
    sc, d = params["recmae_scaling"], params["recmae"]["embed_dim"]
    if not sc["long_run_epochs"]:
        return [], 0.0, 0.0
    t0 = time.perf_counter()
    paths = train_long_run(params, train_maps_dbm, folder, d, sc["long_run_epochs"], sc["long_run_snapshots"], device=device)
    trained_now_s = time.perf_counter() - t0
    recorded_s = sum(h["time_s"] for h in load_history(folder, d, sc["long_run_epochs"]))
    rows = long_run_rows(paths, lambda path: _test_mse(params, _reconstructor(params, device, checkpoint=path), test_maps_dbm))
    return rows, recorded_s, trained_now_s


@dataclass(frozen=True)
class PowerLaw:
    """MSE(E) = a · E^−b, fitted in log-log space. cov: covariance of (log a, b); n: budgets fitted."""

    log_a: float
    b: float
    cov: np.ndarray
    n: int

    def __call__(self, epochs) -> np.ndarray:
        return np.exp(self.log_a) * np.asarray(epochs, float) ** -self.b

    def draws(self, n: int = 4000, seed: int = 0) -> np.ndarray:
        """[n, 2] bootstrap draws of (log a, b) from N(fit, cov)."""
        rng = np.random.default_rng(seed)
        return rng.multivariate_normal([self.log_a, self.b], self.cov, size=n, method="eigh")

    def band(self, epochs, n: int = 4000, seed: int = 0, q=(2.5, 97.5)) -> np.ndarray:
        """[2, len(epochs)] quantiles of the fitted curve at `epochs` (parameter uncertainty only)."""
        d = self.draws(n, seed)
        curves = np.exp(d[:, :1]) * np.asarray(epochs, float)[None] ** -d[:, 1:]
        return np.percentile(curves, q, axis=0)

    def crossing(self, level: float) -> float:
        """Epochs at which the fitted curve reaches `level` (inf if it never falls to it)."""
        if level <= 0 or self.b <= 0:
            return float("inf")
        return float(np.exp((self.log_a - np.log(level)) / self.b))

    def crossing_band(self, level: float, n: int = 4000, seed: int = 0, q=(2.5, 97.5)) -> np.ndarray:
        """Quantiles of the crossing epochs over the bootstrap draws (inf where a draw does not fall)."""
        d = self.draws(n, seed)
        with np.errstate(divide="ignore", over="ignore"):
            e = np.where(d[:, 1] > 0, np.exp((d[:, 0] - np.log(level)) / np.where(d[:, 1] > 0, d[:, 1], 1.0)), np.inf)
        return np.percentile(e, q)


def fit_power_law(epochs, mse) -> PowerLaw:
    """Least squares of log MSE on log E. With two budgets the fit is exact and its covariance zero."""
    e, m = np.asarray(epochs, float), np.asarray(mse, float)
    if len(e) < 2 or len(e) != len(m):
        raise ValueError(f"a power law needs at least two (epochs, MSE) pairs of equal length, got {len(e)} and {len(m)}")
    if not (np.all(np.isfinite(m)) and np.all(m > 0) and np.all(e > 0)):
        raise ValueError(f"epochs and MSE values must be positive and finite, got {list(epochs)} and {list(mse)}")
    x, y = np.log(e), np.log(m)
    X = np.stack([np.ones_like(x), -x], axis=1)
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    dof = len(x) - 2
    s2 = float(np.sum((y - X @ coef) ** 2) / dof) if dof > 0 else 0.0
    cov = s2 * np.linalg.inv(X.T @ X)
    return PowerLaw(float(coef[0]), float(coef[1]), cov, len(x))


def fit_table(rows: list[dict], fit_from: int, extrapolate_to: int, references: dict[str, dict[float, float]],
              seed: int = 0) -> tuple[list[dict], dict]:
    """Per (D, ρ): the power law on budgets ≥ fit_from, MSE extrapolated to `extrapolate_to` epochs (with its
    band), and the epochs at which it reaches each reference (e.g. {"Kriging": {0.1: 0.365, ...}}); b_last is the
    local exponent between the two largest budgets (below b: the curve is flattening, the fit optimistic).

    rows: {"embed_dim", "epochs", "rho", "mse_db2"}. -> (table rows, {(D, ρ): PowerLaw})."""
    out, laws = [], {}
    for d in sorted({r["embed_dim"] for r in rows}):
        for rho in sorted({r["rho"] for r in rows}, reverse=True):
            pts = sorted((r["epochs"], r["mse_db2"]) for r in rows
                         if r["embed_dim"] == d and r["rho"] == rho and r["epochs"] >= fit_from)
            law = laws[(d, rho)] = fit_power_law(*zip(*pts))
            lo, hi = law.band([extrapolate_to], seed=seed)[:, 0]
            (e1, m1), (e2, m2) = pts[-2:]
            row = {"embed_dim": d, "rho": rho, "budgets_fitted": law.n, "a": float(np.exp(law.log_a)), "b": law.b,
                   "b_std": float(np.sqrt(law.cov[1, 1])), "b_last": float(np.log(m1 / m2) / np.log(e2 / e1)),
                   f"mse_at_{extrapolate_to}_db2": float(law(extrapolate_to)),
                   "band_lo_db2": float(lo), "band_hi_db2": float(hi)}
            for name, levels in references.items():
                level = levels[rho]
                c_lo, c_hi = law.crossing_band(level, seed=seed)
                row.update({f"epochs_to_{name}": law.crossing(level), f"epochs_to_{name}_lo": float(c_lo),
                            f"epochs_to_{name}_hi": float(c_hi)})
            out.append(row)
    return out, laws


def same_recipe(params: dict) -> bool:
    """Is the main RecMAE run (the recmae section) a run of this study's recipe, at a width it fits and a budget
    it did not run? Then it is a held-out point: same layers, heads and optimiser, its warm-up the study's share."""
    rm, sc = params["recmae"], params["recmae_scaling"]
    return (rm["embed_dim"] in sc["embed_dims"] and rm["epochs"] not in sc["epochs"]
            and rm["warmup_epochs"] == warmup_epochs(rm["epochs"], sc["warmup_fraction"]))


def held_out(laws: dict, embed_dim: int, epochs: int, measured: dict[float, float], seed: int = 0) -> list[dict]:
    """The fitted law of width `embed_dim` at `epochs`, beside a run's measured MSE {ρ: dB²} at that budget.
    -> per ρ {"rho", "epochs", "predicted_db2", "band_lo_db2", "band_hi_db2", "measured_db2", "inside_band",
    "measured_over_predicted"}."""
    out = []
    for rho, mse in sorted(measured.items(), reverse=True):
        law = laws[(embed_dim, rho)]
        lo, hi = law.band([epochs], seed=seed)[:, 0]
        pred = float(law(epochs))
        out.append({"rho": rho, "epochs": epochs, "predicted_db2": pred, "band_lo_db2": float(lo), "band_hi_db2": float(hi),
                    "measured_db2": float(mse), "inside_band": bool(lo <= mse <= hi), "measured_over_predicted": mse / pred})
    return out


def metric_levels(metrics: dict, slug: str, ratios) -> dict[float, float]:
    """{ρ: MSE dB²} of one method from a metrics file (results/metrics/reconstruction.json: slug → rho_10 → mse_db2)."""
    return {rho: metrics[slug][f"rho_{round(100 * rho)}"]["mse_db2"] for rho in ratios}


def long_run_rows(paths: list[Path], evaluate) -> list[dict]:
    """The long run's points: one row per (checkpoint, ρ) of `paths` (train_long_run's snapshots, then its final
    checkpoint). evaluate(path) -> [{"rho", "mse_db2", "mse_db2_std"}] (the test MSE over the mask seeds).
    -> {"epochs", "of_epochs", "finished", "rho", "mse_db2", "mse_db2_std"}: a snapshot has finished False."""
    rows = []
    for path in paths:
        state = load_checkpoint(Path(path))
        done, total = state["epoch"], state["config"]["epochs"]
        for r in evaluate(path):
            rows.append({"epochs": done, "of_epochs": total, "finished": done == total, "rho": r["rho"],
                         "mse_db2": r["mse_db2"], "mse_db2_std": r["mse_db2_std"]})
    return rows


def long_run_verdict(long_rows: list[dict], laws: dict, refit_laws: dict, embed_dim: int,
                     references: dict[str, dict[float, float]], extrapolate_to: int, seed: int = 0) -> list[dict]:
    """Per long-run point and ρ: the measured MSE beside the study's fit at that epoch (with its band), each
    reference's level and whether the point is below it; for the finished run also the fit refitted with it
    (`refit_laws`), extrapolated to `extrapolate_to` epochs, and where that refit reaches each reference."""
    out = []
    for r in long_rows:
        law = laws[(embed_dim, r["rho"])]
        lo, hi = law.band([r["epochs"]], seed=seed)[:, 0]
        row = {"epochs": r["epochs"], "of_epochs": r["of_epochs"], "finished": r["finished"], "rho": r["rho"],
               "measured_db2": r["mse_db2"], "measured_std_db2": r["mse_db2_std"], "predicted_db2": float(law(r["epochs"])),
               "band_lo_db2": float(lo), "band_hi_db2": float(hi), "inside_band": bool(lo <= r["mse_db2"] <= hi)}
        for name, levels in references.items():
            row[f"{name}_db2"] = levels[r["rho"]]
            row[f"below_{name}"] = bool(r["mse_db2"] < levels[r["rho"]])
        if r["finished"]:
            refit = refit_laws[(embed_dim, r["rho"])]
            row.update({"refit_b": refit.b, f"refit_at_{extrapolate_to}_db2": float(refit(extrapolate_to))})
            for name, levels in references.items():
                row[f"refit_epochs_to_{name}"] = refit.crossing(levels[r["rho"]])
        out.append(row)
    return out
