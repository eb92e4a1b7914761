"""Training-seed spread of the learned reconstructors (beyond the paper), and claim checks based on it.

Table II's ± is over mask seeds (where the sensors are); a learned model has a second source of noise, its
training seed (initialisation, training masks, batch order). Each model is trained again with the seeds of
`training_seeds.seeds` (its own section's seed is the main stage's run); every run is evaluated on the same
test masks, and the spread is taken over training seeds of each run's mask-seed mean.
"""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from laeutils.reconstruction.ae import AEReconstructor, train_ae
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor, train_recmae
from laeutils.reconstruction.recmae_residual import RecMAETPSReconstructor, train_recmae_tps
from laeutils.reconstruction.training import load_checkpoint

# Table II's name of each learned model -> its params section (whose `seed` is the main stage's run), which is
# also the data folder of the main stage's checkpoint
SECTIONS = {"RecMAE": "recmae", RecMAETPSReconstructor.name: "recmae_tps", "AE": "ae"}


def with_seed(params: dict, section: str, seed: int) -> dict:
    """A copy of `params` whose `section` trains with `seed`."""
    p = copy.deepcopy(params)
    p[section]["seed"] = int(seed)
    return p


def train(params: dict, model: str, seed: int, train_maps_dbm: np.ndarray, checkpoint: Path, progress: bool = True):
    """Train (or resume) `model` (a key of SECTIONS) with training seed `seed` into `checkpoint`."""
    fn = {"recmae": train_recmae, "recmae_tps": train_recmae_tps, "ae": train_ae}[SECTIONS[model]]
    return fn(with_seed(params, SECTIONS[model], seed), train_maps_dbm, checkpoint, progress=progress, on_mismatch="restart")


def reconstructor(params: dict, model: str, checkpoint: Path):
    """The reconstructor of a finished checkpoint of `model`, with Table II's inference settings."""
    bs = params["evaluation"]["batch_size"]
    if model == "RecMAE":
        return RecMAEReconstructor.from_checkpoint(checkpoint, r_patch=params["recmae"]["r_patch_inference"],
                                                  patch_draws=params["recmae"]["patch_draws"], batch_size=bs)
    if model == RecMAETPSReconstructor.name:
        return RecMAETPSReconstructor.from_checkpoint(checkpoint, cell_m=params["grid"]["cell_m"],
                                                      r_patch=params["recmae_tps"]["r_patch_inference"],
                                                      patch_draws=params["recmae_tps"]["patch_draws"], batch_size=bs)
    if model == "AE":
        return AEReconstructor.from_checkpoint(checkpoint, batch_size=bs)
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


def claims(spread_rows: list[dict], variant: str, baselines: dict[str, dict[float, float]]) -> list[dict]:
    """Is `variant` below each baseline at each ρ, judged over training seeds?

    baselines: {name: {ρ: MSE dB²}} (methods without a training seed: Kriging, TPS). holds: every training seed of
    the variant is below the baseline; margin_in_std: (baseline − mean) / training-seed std (inf for a zero std);
    established: holds and the margin is at least two training-seed stds."""
    out = []
    for s in spread_rows:
        if s["method"] != variant:
            continue
        for name, levels in baselines.items():
            base = levels[s["rho"]]
            margin = base - s["mse_db2"]
            k = margin / s["training_seed_std"] if s["training_seed_std"] > 0 else (np.inf if margin > 0 else -np.inf)
            holds = s["max_db2"] < base
            out.append({"variant": variant, "baseline": name, "rho": s["rho"], "variant_db2": s["mse_db2"],
                        "variant_std_db2": s["training_seed_std"], "worst_seed_db2": s["max_db2"], "baseline_db2": base,
                        "margin_db2": margin, "margin_in_std": float(k), "training_seeds": s["training_seeds"],
                        "holds": bool(holds), "established": bool(holds and k >= 2)})
    return out


def figure(rows: list[dict], spread_rows: list[dict], references: dict[str, dict[float, float]]):
    """One panel per ρ: every training seed's MSE (dots) and the mean ± std over seeds (bar) per model, with the
    classical references as lines (log scale)."""
    import matplotlib.pyplot as plt

    rhos = sorted({r["rho"] for r in spread_rows}, reverse=True)
    methods = list(dict.fromkeys(r["method"] for r in spread_rows))
    fig, axes = plt.subplots(1, len(rhos), figsize=(3.6 * len(rhos), 3.6), squeeze=False)
    for ax, rho in zip(axes[0], rhos):
        for i, m in enumerate(methods):
            per_seed = {}
            for r in rows:
                if r["method"] == m and r["rho"] == rho:
                    per_seed.setdefault(r["training_seed"], []).append(r["mse_db2"])
            ax.plot([i] * len(per_seed), [np.mean(v) for v in per_seed.values()], "o", ms=4, color="0.5")
            s = next(x for x in spread_rows if x["method"] == m and x["rho"] == rho)
            ax.errorbar([i + 0.15], [s["mse_db2"]], yerr=[s["training_seed_std"]], fmt="s", color="C0", capsize=3)
        for j, (name, levels) in enumerate(references.items()):
            ax.axhline(levels[rho], color=f"C{j + 1}", ls="--", lw=1, label=name)
        ax.set(yscale="log", xticks=range(len(methods)), title=f"ρ = {rho:.0%}")
        ax.set_xticklabels([m.replace(" (ours)", "") for m in methods], rotation=20)
    axes[0][0].set_ylabel("test MSE (dB²)")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle("Training-seed spread: each seed (grey), mean ± std over seeds (blue)")
    fig.tight_layout()
    return fig


def render_markdown(spread_rows: list[dict], claim_rows: list[dict], seeds: list[int]) -> str:
    """The comparison text: the spread table and the claim check, in words."""
    lines = ["# Training-seed spread (beyond the paper)", "",
             f"Each learned model trained with {len(seeds)} seeds ({', '.join(map(str, seeds))}); every run evaluated on "
             "the same test masks as Table II. Mean ± std over training seeds of each run's mean over mask seeds "
             "(MSE, dB²), and the lowest and highest run.", "",
             "| method | ρ | MSE (dB²) | min – max |", "|---|---|---|---|"]
    for s in spread_rows:
        lines.append(f"| {s['method']} | {s['rho']:.0%} | {s['mse_db2']:.3f} ± {s['training_seed_std']:.3f} | "
                     f"{s['min_db2']:.3f} – {s['max_db2']:.3f} |")
    lines += ["", "## Claim: the variant is below each classical baseline at every ρ", "",
              "holds = every training seed is below; established = holds with a margin of at least 2 training-seed stds.", "",
              "| variant | baseline | ρ | variant (dB²) | baseline (dB²) | margin (std) | holds | established |",
              "|---|---|---|---|---|---|---|---|"]
    for c in claim_rows:
        lines.append(f"| {c['variant']} | {c['baseline']} | {c['rho']:.0%} | "
                     f"{c['variant_db2']:.3f} ± {c['variant_std_db2']:.3f} | "
                     f"{c['baseline_db2']:.3f} | {c['margin_in_std']:.1f} | {'yes' if c['holds'] else 'no'} | "
                     f"{'yes' if c['established'] else 'no'} |")
    if claim_rows:
        held = [c for c in claim_rows if c["holds"]]
        est = [c for c in claim_rows if c["established"]]
        lines += ["", f"Of {len(claim_rows)} (baseline, ρ) pairs the claim holds at {len(held)} and is established at "
                  f"{len(est)}." + ("" if len(est) == len(claim_rows) else " Not established: " + "; ".join(
                      f"{c['baseline']} at ρ = {c['rho']:.0%} (margin {c['margin_db2']:+.3f} dB², "
                      f"{c['margin_in_std']:.1f} std)" for c in claim_rows if not c["established"]) + ".")]
    return "\n".join(lines) + "\n"
