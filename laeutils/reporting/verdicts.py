"""The two verdicts `results/paper_comparison.md` opens with, decided from the numbers (issue 44):

    render(metrics, scaling, profile, study)   -> Markdown

1. Table II's claim: RecMAE below Kriging at ρ = 10 / 5 / 3 %, at the profile's budget and at notebook 11's long
   run (`scaling`: results/studies/metrics/recmae_scaling.json, empty without `make studies`).
2. Ours: a planner that uses what the UAVs observe beats the best fixed move sequence (the open loop) by more than
   2 std over seeds: MADP, and the policies of studies/teacher_distillation (`study`: its distil.json, compared only
   when it ran in the results' `profile`).

metrics: {file stem: content} of results/metrics/. Cumulative MSEs Σ_t E_t in dB² (Eq. objective), MSEs in dB².
"""
from __future__ import annotations

import statistics
from pathlib import Path

from laeutils.reporting.text import num

DISTILLATION = Path("studies") / "teacher_distillation" / "results" / "distil.json"  # the study's result (a file read,
# not an import: nothing in laeutils imports a study), an input of the summary stage beside the metrics

HEAD = ("# Two verdicts, decided\n\n"
        "Generated from `results/metrics/`, `results/studies/metrics/` (`make studies`) and the distillation "
        "study's result. The first is Table II's claim; the second asks whether a learned planner's gain can come "
        "from what the UAVs observe at all (ours: the paper compares MADP with other learners and Random only). "
        "The sections after this one check every claim of the paper, one by one.\n")


def _verdict(holds: bool) -> str:
    return "holds" if holds else "does not hold"


def table_ii(metrics: dict, scaling: dict) -> list[str]:
    """RecMAE against Kriging per ρ, at the profile's budget and at the long run's finished budget."""
    rec, kr = metrics.get("reconstruction", {}).get("recmae", {}), metrics.get("reconstruction", {}).get("kriging", {})
    rhos = [r for r in ("rho_10", "rho_5", "rho_3") if r in rec and r in kr]
    if not rhos:
        return []
    lines = ["- **RecMAE has the lowest MSE of Table II** (below Kriging at ρ = 10 / 5 / 3 %): "
             + _verdict(all(rec[r]["mse_db2"] < kr[r]["mse_db2"] for r in rhos)) + " at the profile's budget ("
             + ", ".join(f"{num(rec[r]['mse_db2'], '.3f')} vs {num(kr[r]['mse_db2'], '.3f')}" for r in rhos) + " dB²)."]
    long = {k.split("_rho_")[1]: v for k, v in scaling.get("long_run", {}).items()
            if v.get("finished") and v["epochs"] == v.get("of_epochs")}
    if long:
        e = next(iter(long.values()))["epochs"]
        n = sum(v["below_Kriging"] for v in long.values())
        lines.append(f"  At {e} epochs (notebook 11's long run) it is below Kriging at {n} of {len(long)} sensing ratios ("
                     + ", ".join(f"{num(v['measured_db2'], '.3f')} vs {num(v['Kriging_db2'], '.3f')}" for v in long.values())
                     + " dB²): " + ("the ranking changes with the compute." if n else "more compute does not change it."))
    return lines


def observation(metrics: dict, profile: str, study: dict | None) -> list[str]:
    """MADP and the distillation study's policies against the open loop, by more than 2 std over seeds."""
    plan = metrics.get("planning", {}).get("stage1", {})
    if not {"madp", "open_loop"} <= set(plan):
        return []
    ol, md, sd = plan["open_loop"]["cumulative_mse_db2"], plan["madp"]["cumulative_mse_db2"], plan["madp"]["std"]
    lines = [f"- **(ours) A planner that uses what the UAVs observe beats the best fixed move sequence** (the open "
             f"loop, {num(ol, '.2f')} dB²; by more than 2 std over seeds): MADP {num(md, '.2f')} ± {num(sd, '.2f')} "
             f"dB² — {_verdict(ol - md > 2 * sd)}."]
    if study is None:
        return lines
    ran_in = study.get("settings", {}).get("profile")
    if ran_in != profile:
        return lines + [f"  (The distillation study ran in the `{ran_in}` profile, these results in `{profile}`: not "
                        "compared.)"]
    for key, label in (("distilled_db2", "MADP distilled from the present-field oracle (DAgger)"),
                       ("finetuned_db2", "The same, fine-tuned by MADP's RL (BC + Q)")):
        v = [s[key] for s in study["seeds"].values() if key in s]
        if v:
            mean, std = statistics.mean(v), statistics.stdev(v) if len(v) > 1 else 0.0
            lines.append(f"  {label}: {num(mean, '.2f')} ± {num(std, '.2f')} dB² over {len(v)} seeds — "
                         f"{_verdict(ol - mean > 2 * std)}.")
    po = study["yardsticks"].get("present_oracle", {}).get("cumulative_mse_db2")
    if po is not None:
        lines.append(f"  The teacher, which sees the present slot's truth, reaches {num(po, '.2f')} dB² "
                     "(`studies/teacher_distillation/README.md`).")
    return lines


def render(metrics: dict, scaling: dict, profile: str, study: dict | None) -> str:
    return HEAD + "\n" + "\n".join(table_ii(metrics, scaling) + observation(metrics, profile, study))
