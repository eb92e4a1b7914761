"""Stage 1 in words: Table II beside the paper and its claims (notebook 04), the compute-scaling study (11) and the
training-seed study (12). Each function reads the rows the science modules return and writes text."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from laeutils.core import io
from laeutils.reporting.files import save_table
from laeutils.reporting.paper import reduction
from laeutils.reporting.text import md_table, verdict

METRIC_KEYS = ("mse_db2", "mse_db2_std", "mse_unobserved_db2", "rmse_db", "nmse", "above_p_max_frac")
# measured times: they differ from run to run and machine to machine, so they live in results/timings/, never
# beside the science (issue 43 item 7)
TIMING_KEYS = ("time_s", "time_s_std", "time_per_frame_ms", "time_per_frame_ms_std")


def without_timings(rows: list[dict]) -> list[dict]:
    """The rows without their measured times (TIMING_KEYS)."""
    return [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in rows]


def write_times(summary: list[dict], path_stem: Path, reported: dict | None = None) -> None:
    """The inference times of E.summarise's rows (s for the whole test set, mean ± std over mask seeds; ms per
    frame) as a table under results/timings/, with the paper's Table II time where `reported` has one."""
    rep = (reported or {}).get("table_II_reconstruction", {})
    rows = []
    for r in summary:
        paper = rep.get(f"rho_{r['rho']:.2f}", {}).get(r["method"], {}).get("time_s")
        rows.append({"method": r["method"], "rho": f"{r['rho']:.0%}", "time (s)": f"{r['time_s']:.2f} ± {r['time_s_std']:.2f}",
                     "per frame (ms)": f"{r['time_per_frame_ms']:.3f}",
                     **({"the paper's time (s)": "" if paper is None else f"{paper:g}"} if reported else {})})
    save_table(rows, path_stem)


def write_table_ii(summary: list[dict], methods: list, results: Path, reported: dict | None = None) -> str:
    """Table II's files from E.summarise's rows (one per method and ρ; sorted in place by `methods`' order, densest
    ρ first): tables/table_II_reconstruction (every column but the times), tables/table_II (the paper's columns
    but its time, also LaTeX), tables/table_II_mse_by_rho (one column per method, for `dvc plots`),
    metrics/reconstruction.json (by method slug and `rho_<percent>`) and timings/table_II_time (Table II's time
    column, ours beside the paper's from `reported`). methods: the reconstructors, with `name` and `slug`.
    -> Table II as Markdown."""
    order = [m.name for m in methods]
    slug = {m.name: m.slug for m in methods}
    summary.sort(key=lambda r: (order.index(r["method"]), -r["rho"]))
    table = [{"method": r["method"], "rho": f"{r['rho']:.0%}", "MSE (dB²)": f"{r['mse_db2']:.3f} ± {r['mse_db2_std']:.3f}",
              "cells above P_max": f"{r['above_p_max_frac']:.2%}"} for r in summary]
    save_table(without_timings(summary), results / "tables" / "table_II_reconstruction", floatfmt=".4f")
    save_table(table, results / "tables" / "table_II", latex=True)
    write_times(summary, results / "timings" / "table_II_time", reported)
    metrics = {}
    for r in summary:
        metrics.setdefault(slug[r["method"]], {})[f"rho_{round(100 * r['rho'])}"] = {k: r[k] for k in METRIC_KEYS}
    io.save_metrics(results / "metrics" / "reconstruction.json", metrics)
    wide = [{"rho": rho, **{slug[m]: next(r["mse_db2"] for r in summary if r["method"] == m and r["rho"] == rho)
                            for m in order}} for rho in sorted({r["rho"] for r in summary})]
    save_table(wide, results / "tables" / "table_II_mse_by_rho", floatfmt=".4f")
    return (results / "tables" / "table_II.md").read_text()


def planning_reconstructor_metrics(rows: list[dict]) -> dict:
    """Notebook 05's metrics/planning_reconstructor.json: {layout: {reconstructor key: its numbers}} from rows
    with "masks" (the layout), "key" and evaluate_on_masks' numbers."""
    metrics = {}
    for r in rows:
        metrics.setdefault(r["masks"], {})[r["key"]] = {k: r[k] for k in ("mse_db2", "mse_unobserved_db2", "nmse",
                                                                          "above_p_max_frac", "sensed_fraction")}
    return metrics


def table2_comparison(summary: list[dict], reported: dict, methods=("RecMAE", "AE", "Kriging")) -> tuple[list[dict], list[str]]:
    """Rows (method, ρ, our MSE ± std, paper MSE) and the claims checked, as text lines (the times: write_times)."""
    ours = {(r["method"], round(r["rho"], 4)): r for r in summary}
    rep = reported["table_II_reconstruction"]
    rows, claims = [], []
    ratios = sorted({round(r["rho"], 4) for r in summary}, reverse=True)
    for rho in ratios:
        paper = rep.get(f"rho_{rho:.2f}", {})
        for m in methods:
            o = ours.get((m, rho))
            if o is None:
                continue
            p = paper.get(m, {})
            rows.append({"method": m, "rho": rho, "mse_db2 (ours)": o["mse_db2"], "std (ours)": o["mse_db2_std"],
                         "mse_db2 (paper)": p.get("mse", float("nan"))})
    for rho in ratios:  # references (the genie) are not competitors
        best = min((r for r in summary if round(r["rho"], 4) == rho and not r["method"].startswith("Genie")),
                   key=lambda r: r["mse_db2"])
        rec = ours.get(("RecMAE", rho))
        holds = best["method"] == "RecMAE"
        claims.append(f"- ρ = {rho:.0%}: RecMAE has the lowest MSE of all methods (genie excluded) — "
                      f"{verdict(holds)} (lowest: {best['method']}, {best['mse_db2']:.3f} dB²"
                      + ("" if holds or rec is None else f"; RecMAE {rec['mse_db2']:.3f} dB²") + ").")
        for other in ("AE", "Kriging"):
            o = ours.get((other, rho))
            if rec and o:
                claims.append(f"- ρ = {rho:.0%}: RecMAE below {other} — "
                              f"{verdict(rec['mse_db2'] < o['mse_db2'])} "
                              f"({rec['mse_db2']:.3f} vs {o['mse_db2']:.3f} dB²).")
    low = min(ratios)
    rec, ae, kr = ours.get(("RecMAE", low)), ours.get(("AE", low)), ours.get(("Kriging", low))
    if rec and ae and kr:
        r_ae, r_kr = reduction(rec["mse_db2"], ae["mse_db2"]), reduction(rec["mse_db2"], kr["mse_db2"])
        claims.append(f"- Reduction at ρ = {low:.0%} vs AE: ours {r_ae:+.2%}, paper {rep['claimed_reduction_vs_AE']:.2%}; "
                      f"vs Kriging: ours {r_kr:+.2%}, paper {rep['claimed_reduction_vs_Kriging']:.2%} "
                      "(reduction = (other − RecMAE) / other; negative means RecMAE is worse).")
        p_low = rep.get(f"rho_{low:.2f}", {})
        p_kr, p_ae = p_low.get("Kriging", {}).get("mse", float("nan")), p_low.get("AE", {}).get("mse", float("nan"))
        claims.append(f"- Kriging below AE at ρ = {low:.0%} (the paper: {p_kr:.2f} vs {p_ae:.2f} dB²) — "
                      f"{verdict(kr['mse_db2'] < ae['mse_db2'])} "
                      f"({kr['mse_db2']:.3f} vs {ae['mse_db2']:.3f} dB²).")
    return rows, claims


def variant_claims(summary: list[dict], name: str, rivals=("Kriging", "TPS"), train_s: dict | None = None) -> list[str]:
    """Lines for a method beyond the paper: at every ρ, below each rival — holds / does not hold — and its
    reduction against the best rival ((best − ours) / best); train_s: method -> training time (s), listed."""
    ours = {(r["method"], round(r["rho"], 4)): r for r in summary}
    lines = []
    for rho in sorted({round(r["rho"], 4) for r in summary}, reverse=True):
        v = ours.get((name, rho))
        found = [ours[(m, rho)] for m in rivals if (m, rho) in ours]
        if v is None or not found:
            continue
        best = min(found, key=lambda r: r["mse_db2"])
        below = all(v["mse_db2"] < r["mse_db2"] for r in found)
        lines.append(f"- ρ = {rho:.0%}: {name} below {' and '.join(r['method'] for r in found)} — "
                     f"{verdict(below)} ({v['mse_db2']:.3f} ± {v['mse_db2_std']:.3f} dB² vs "
                     + ", ".join(f"{r['method']} {r['mse_db2']:.3f}" for r in found)
                     + f"; {reduction(v['mse_db2'], best['mse_db2']):+.1%} against {best['method']}).")
    if train_s:
        lines.append("- Training time on this machine: " + ", ".join(f"{m} {s / 60:.1f} min" for m, s in train_s.items())
                     + "; its inference includes the spline (`results/timings/table_II_time.md`).")
    return lines


def _decade(x: float) -> str:
    """The power of ten just above |x| ("1e-11" for 2.9e-12; "0" for 0): a bound that float noise does not move."""
    return "0" if x == 0 else f"1e{int(np.ceil(np.log10(abs(x))))}"


def render_table2(params: dict, rows: list[dict], claims: list[str], others: list[str], kriging_check: dict,
                    reported: dict, variant: list[str] | None = None) -> str:
    """results/comparison/reconstruction.md (Table II; the summary stage joins it into results/paper_comparison.md);
    every paper figure comes from `reported` (docs/paper_reported.yaml)."""
    rm, settings = params["recmae"], reported["table_I_settings"]
    kr_times = [v["Kriging"]["time_s"] for k, v in reported["table_II_reconstruction"].items()
                if k.startswith("rho_") and "Kriging" in v]
    lines = [
        "# Table II beside the paper",
        "",
        f"Generated by notebook 04 (profile `{params['profile']}`) from this run's numbers and "
        "`docs/paper_reported.yaml`; do not edit by hand.",
        f"RecMAE here: D = {rm['embed_dim']}, L_e = {rm['encoder_layers']}, L_d = {rm['decoder_layers']}, "
        f"{rm['heads']} heads, {rm['epochs']} epochs (the paper: {settings['encoder_layers']} + "
        f"{settings['decoder_layers']} layers, {settings['heads']} heads, {settings['train_epochs']} epochs on GPUs). "
        "MSE in dB² over all pixels, mean ± std over mask seeds. Table II's time column, ours (the whole test set "
        f"on {params['run']['threads']} CPU threads) beside the paper's (3 RTX A6000 GPUs), is "
        "`results/timings/table_II_time.md`: measured times differ from run to run, so they stay out of this file.",
        "",
        *md_table(rows),
        "",
        "## The paper's claims in our runs",
        "",
        *claims,
        "",
        "## Methods the paper leaves out",
        "",
        *others,
        "",
        *(["## Beyond the paper: RecMAE-TPS", "",
           "RecMAE given the thin-plate spline of the sensed cells and trained on its residual (notebook 04; the "
           "paper's RecMAE row above is unchanged). Target: below Kriging and TPS at every ρ.", "", *variant, ""]
          if variant else []),
        "## Kriging time",
        "",
        f"Batched kriging agrees with pykrige (frame by frame, same variogram) on {kriging_check['slots']} slots at "
        f"ρ = {kriging_check['rho']:.0%} within {_decade(kriging_check['max_abs_diff_db'])} dB. Their times, and "
        "pykrige's extrapolated to the test set, are `results/timings/04_kriging_check.md` (the paper reports "
        f"{min(kr_times):.0f}–{max(kr_times):.0f} s for Kriging).",
        "",
    ]
    return "\n".join(lines)


def render_scaling(rows: list[dict], fit_rows: list[dict], sc: dict, references: dict[str, dict[float, float]],
                    paper: dict[float, float], held: list[dict] | None = None, held_dim: int | None = None) -> str:
    """The study's text: what was run, the extrapolation to sc["extrapolate_to"] epochs beside the paper, the
    epochs at which each width's curve reaches each reference, and the held-out main run (width held_dim)."""
    to = sc["extrapolate_to"]
    fmt_e = lambda e: "never" if not np.isfinite(e) else f"{e:,.0f}"  # noqa: E731
    lines = ["# RecMAE: test MSE against training epochs (beyond the paper)", "",
             f"One run per width D ∈ {sc['embed_dims']} and budget E ∈ {sc['epochs']} epochs (each with its own warm-up "
             f"and cosine decay; the recmae section's layers, heads and optimiser), evaluated on Table II's test masks. "
             f"Power law MSE = a · E^−b fitted per (D, ρ) on the budgets E ≥ {sc['fit_from_epochs']} epochs; the "
             f"bands are 95 % intervals of the fitted curve (parameter uncertainty only). Values at {to:,} epochs "
             "are **extrapolations**: a pure power law keeps falling, so they are optimistic if the curve flattens.", "",
             f"| D | ρ | largest budget: MSE (dB²) | b | b of the last doubling | MSE at {to:,} epochs (95 % band) | "
             f"paper's RecMAE at {to:,} |" + "".join(f" epochs to reach {n} (95 % band) |" for n in references),
             "|---|---|---|---|---|---|---|" + "---|" * len(references)]
    for f in fit_rows:
        d, rho = f["embed_dim"], f["rho"]
        e_max, m_max = max((r["epochs"], r["mse_db2"]) for r in rows if r["embed_dim"] == d and r["rho"] == rho)
        cells = "".join(f" {fmt_e(f[f'epochs_to_{n}'])} ({fmt_e(f[f'epochs_to_{n}_lo'])} – {fmt_e(f[f'epochs_to_{n}_hi'])}) |"
                        for n in references)
        lines.append(f"| {d} | {rho:.0%} | {e_max}: {m_max:.3f} | {f['b']:.2f} ± {f['b_std']:.2f} | {f['b_last']:.2f} | "
                     f"{f[f'mse_at_{to}_db2']:.3f} ({f['band_lo_db2']:.3f} – {f['band_hi_db2']:.3f}) | "
                     f"{paper.get(rho, float('nan')):.2f} |" + cells)
    lines += ["", "References (Table II of this pipeline, dB²): " + "; ".join(
        f"{n} " + " / ".join(f"{v:.3f}" for _, v in sorted(lv.items(), reverse=True)) for n, lv in references.items())
        + " at ρ = " + " / ".join(f"{r:.0%}" for r in sorted(next(iter(references.values())), reverse=True)) + "."]
    for n in references:
        reach = [f for f in fit_rows if np.isfinite(f[f"epochs_to_{n}"]) and f[f"epochs_to_{n}"] <= to]
        lines.append(f"- {n}: the fitted curve reaches it within {to:,} epochs for {len(reach)} of {len(fit_rows)} "
                     "(D, ρ) pairs"
                     + (": " + ", ".join(f"D {f['embed_dim']} at ρ {f['rho']:.0%}" for f in reach) if reach else "") + ".")
    flat = [f for f in fit_rows if f["b_last"] < f["b"] - 2 * f["b_std"]]
    if flat:
        lines.append(f"- The curve flattens: for {len(flat)} of {len(fit_rows)} (D, ρ) pairs the exponent of the last doubling "
                     "is more than 2 standard errors below the fitted b, so the fit overstates later gains and its "
                     "extrapolation is a lower bound on the error, not an estimate.")
    below = [f for f in fit_rows if f["rho"] in paper and f[f"mse_at_{to}_db2"] <= paper[f["rho"]]]
    lines.append(f"- The paper's RecMAE at {to:,} epochs: the extrapolation is at or below it for {len(below)} of "
                 f"{len(fit_rows)} (D, ρ) pairs" + (": " + ", ".join(f"D {f['embed_dim']} at ρ {f['rho']:.0%}" for f in below)
                                                    if below else "") + ".")
    if held:
        e = held[0]["epochs"]
        lines += ["", f"## The held-out test: Table II's RecMAE (D {held_dim}, {e} epochs, the same recipe)", "",
                  f"The fit of D {held_dim} has not seen this run; its prediction at {e} epochs beside what the run "
                  "measured:", "",
                  "| ρ | predicted (dB², 95 % band) | measured (dB²) | measured / predicted | inside the band |",
                  "|---|---|---|---|---|"]
        lines += [f"| {h['rho']:.0%} | {h['predicted_db2']:.3f} ({h['band_lo_db2']:.3f} – {h['band_hi_db2']:.3f}) | "
                  f"{h['measured_db2']:.3f} | {h['measured_over_predicted']:.2f} | {'yes' if h['inside_band'] else 'no'} |"
                  for h in held]
        worse = [h for h in held if h["measured_db2"] > h["band_hi_db2"]]
        better = [h for h in held if h["measured_db2"] < h["band_lo_db2"]]
        finding = (f"above the band at {len(worse)} of {len(held)} ρ: the curve flattens faster than the power law, whose "
                   "extrapolation is then optimistic" if worse else
                   f"below the band at {len(better)} of {len(held)} ρ: training gains more than the fit says" if better else
                   f"inside the band at every ρ: the power law holds out to {e} epochs")
        lines += ["", f"- The measured error is {finding}."]
    return "\n".join(lines) + "\n"


def render_long_run(verdict: list[dict], embed_dim: int, references: list[str], extrapolate_to: int) -> str:
    """The long run's section (scaling.long_run_verdict's rows): each point beside the fit and the references,
    then what the fit refitted with the finished run predicts, and the answer: does RecMAE cross each reference."""
    if not verdict:
        return ""
    total = verdict[0]["of_epochs"]
    fmt_e = lambda e: "never" if not np.isfinite(e) else f"{e:,.0f}"  # noqa: E731
    lines = ["", f"## The long run: D {embed_dim}, one {total}-epoch schedule", "",
             f"Table II's recipe (the recmae section's model and optimiser), its warm-up and cosine decay stretched over "
             f"{total} epochs. Its weights are also evaluated on the way (snapshots): a snapshot is where this schedule "
             "stands, its learning rate not yet decayed, so it is above what a finished run of that budget reaches. "
             "Test MSE over the evaluation's mask seeds (mean ± std over seeds, dB²).", "",
             "| epochs | ρ | measured (dB²) | the fit predicts (95 % band) | "
             + " | ".join(f"{n} (dB²)" for n in references) + " | below " + " / ".join(references) + " |",
             "|---|---|---|---|" + "---|" * len(references) + "---|"]
    for v in verdict:
        what = f"{v['epochs']} (finished)" if v["finished"] else f"{v['epochs']} of {v['of_epochs']}"
        lines.append(f"| {what} | {v['rho']:.0%} | {v['measured_db2']:.3f} ± {v['measured_std_db2']:.3f} | "
                     f"{v['predicted_db2']:.3f} ({v['band_lo_db2']:.3f} – {v['band_hi_db2']:.3f}) | "
                     + " | ".join(f"{v[f'{n}_db2']:.3f}" for n in references) + " | "
                     + " / ".join("yes" if v[f"below_{n}"] else "no" for n in references) + " |")
    final = [v for v in verdict if v["finished"]]
    lines += ["", f"Refitted with the finished long run (and Table II's run where it is a held-out point), the power "
              f"law predicts at {extrapolate_to:,} epochs:", ""]
    lines += [f"- ρ {v['rho']:.0%}: {v[f'refit_at_{extrapolate_to}_db2']:.3f} dB² (b = {v['refit_b']:.2f}); it reaches "
              + ", ".join(f"{n} at {fmt_e(v[f'refit_epochs_to_{n}'])} epochs" for n in references) + "." for v in final]
    for n in references:
        crossed = [v for v in final if v[f"below_{n}"]]
        lines.append(f"- **{n}**: the {total}-epoch run is below it at {len(crossed)} of {len(final)} ρ"
                     + (": " + ", ".join(f"{v['rho']:.0%}" for v in crossed) if crossed else "") + ".")
    return "\n".join(lines) + "\n"


def training_seed_claims(spread_rows: list[dict], variant: str, baselines: dict[str, dict[float, float]]) -> list[dict]:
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


def render_training_seeds(spread_rows: list[dict], claim_rows: list[dict], seeds: list[int]) -> str:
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
