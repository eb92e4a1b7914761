"""Our numbers beside the paper's (docs/paper_reported.yaml), and which claims hold, written from the numbers."""
from __future__ import annotations

from pathlib import Path

import yaml


def load_reported(path: str | Path) -> dict:
    return yaml.safe_load(Path(path).read_text())


def reduction(ours: float, other: float) -> float:
    """The paper's 'reduction in reconstruction error': (other − ours) / other."""
    return (other - ours) / other


def table2_comparison(summary: list[dict], reported: dict, methods=("RecMAE", "AE", "Kriging")) -> tuple[list[dict], list[str]]:
    """Rows (method, ρ, our MSE ± std, paper MSE, our time, paper time) and the claims checked, as text lines."""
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
                         "mse_db2 (paper)": p.get("mse", float("nan")), "time_s (ours)": o["time_s"],
                         "time_s (paper)": p.get("time_s", float("nan"))})
    for rho in ratios:  # references (the genie) are not competitors
        best = min((r for r in summary if round(r["rho"], 4) == rho and not r["method"].startswith("Genie")),
                   key=lambda r: r["mse_db2"])
        rec = ours.get(("RecMAE", rho))
        holds = best["method"] == "RecMAE"
        claims.append(f"- ρ = {rho:.0%}: RecMAE has the lowest MSE of all methods (genie excluded) — "
                      f"{'holds' if holds else 'does not hold'} (lowest: {best['method']}, {best['mse_db2']:.3f} dB²"
                      + ("" if holds or rec is None else f"; RecMAE {rec['mse_db2']:.3f} dB²") + ").")
        for other in ("AE", "Kriging"):
            o = ours.get((other, rho))
            if rec and o:
                claims.append(f"- ρ = {rho:.0%}: RecMAE below {other} — "
                              f"{'holds' if rec['mse_db2'] < o['mse_db2'] else 'does not hold'} "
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
                      f"{'holds' if kr['mse_db2'] < ae['mse_db2'] else 'does not hold'} "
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
                     f"{'holds' if below else 'does not hold'} ({v['mse_db2']:.3f} ± {v['mse_db2_std']:.3f} dB² vs "
                     + ", ".join(f"{r['method']} {r['mse_db2']:.3f}" for r in found)
                     + f"; {reduction(v['mse_db2'], best['mse_db2']):+.1%} against {best['method']}).")
    if train_s:
        lines.append("- Training time on this machine: " + ", ".join(f"{m} {s / 60:.1f} min" for m, s in train_s.items())
                     + "; inference includes the spline (Table II's time column).")
    return lines


def _md_table(rows: list[dict], floatfmt: str = ".3f") -> list[str]:
    cols = list(rows[0])
    fmt = lambda v: format(v, floatfmt) if isinstance(v, float) else str(v)  # noqa: E731
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)] + \
           ["| " + " | ".join(fmt(r[c]) for c in cols) + " |" for r in rows]


def render_markdown(params: dict, rows: list[dict], claims: list[str], others: list[str], kriging_check: dict,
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
        "MSE in dB² over all pixels, mean ± std over mask seeds; times are for the whole test set on "
        f"{params['run']['threads']} CPU threads (the paper's on 3 RTX A6000 GPUs).",
        "",
        *_md_table(rows),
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
        f"Batched kriging took {kriging_check['batched_s']:.2f} s and pykrige (frame by frame, same variogram) "
        f"{kriging_check['pykrige_s']:.1f} s on {kriging_check['slots']} slots at ρ = {kriging_check['rho']:.0%}: "
        f"a {kriging_check['speed_up']:.0f}× speed-up, largest difference {kriging_check['max_abs_diff_db']:.1e} dB. "
        f"Extrapolated, pykrige would need {kriging_check['pykrige_test_set_s (extrapolated)']:.0f} s for the test set "
        f"(the paper reports {min(kr_times):.0f}–{max(kr_times):.0f} s).",
        "",
    ]
    return "\n".join(lines)
