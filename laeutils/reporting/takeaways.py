""""What this shows": the closing cell of each notebook, a few sentences written from the results it has just
written (its metrics and tables under `results/`), so that the prose cannot drift from the numbers.

    what_this_shows("04_baselines", results)    -> Markdown (a bulleted list)

One function per notebook, registered in TAKEAWAYS by the notebook's stage name; notebook 07 (one per
training run) passes its run: `what_this_shows("07_planner_training", results, run="madp-stage1-s0")`.
MSEs in dB² (Eq. mse), cumulative MSEs Σ_t E_t in dB² (Eq. objective), powers in dBm.
"""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Callable

from laeutils.core.io import load_json
from laeutils.core.names import PLANNERS, RECONSTRUCTORS
from laeutils.core.paths import results_input
from laeutils.reporting.text import num

NAMES = {**RECONSTRUCTORS, **PLANNERS}  # laeutils.core.names: one name per method everywhere


def _rho_keys(d: dict) -> list[str]:
    """The `rho_<percent>` keys of a metrics entry, densest first (10 / 5 / 3 %)."""
    return sorted((k for k in d if k.startswith("rho_")), key=lambda k: -int(k.split("_")[1]))


def _pct(key: str) -> str:
    return f"{key.split('_')[1]} %"


def _share(v) -> str:
    """A share of the room from Random to the floor, or why there is none (None: too little room to divide)."""
    return "no share (too little room)" if v is None else f"{num(100 * v, '.0f')} %"


def oracle_split(yard: dict) -> str | None:
    """The one-step oracle's advantage over the open loop split by the present-field oracle, in words; None without
    the three yardsticks. yard: {slug: {cumulative_mse_db2}} of one start and reward."""
    if not {"open_loop", "oracle", "present_oracle"} <= set(yard):
        return None
    ol, orc, po = (yard[s]["cumulative_mse_db2"] for s in ("open_loop", "oracle", "present_oracle"))
    if ol - orc <= 0:
        return f"The one-step oracle ({orc:.2f} dB²) is not below the open loop ({ol:.2f} dB²): no advantage to split."
    return (f"The one-step oracle is {ol - orc:.2f} dB² below the open loop ({orc:.2f} against {ol:.2f} dB²); the "
            f"present-field oracle, which scores the moves on the truth of the slot just sensed instead of the next "
            f"one, is {ol - po:.2f} dB² below it ({po:.2f} dB²): knowing the present field is "
            f"{(ol - po) / (ol - orc):.0%} of the oracle's advantage, the future the rest.")


def channel_model(results: Path) -> list[str]:
    with open(results / "tables" / "01_channel_constants.csv", newline="", encoding="utf-8") as f:
        c = {r["quantity"]: float(r["value"]) for r in csv.DictReader(f)}
    p_los = ", ".join(f"{num(v, '.3f')} at {q.split('= ')[1]}" for q, v in c.items() if q.startswith("P_LOS"))
    return [f"The LOS probability falls with the ground distance: {p_los}.",
            f"The free-space loss at the reference distance is {num(c['PL_d0 (dB)'], '.1f')} dB; no pixel of a map "
            f"with 5 UEs can exceed {num(c['strongest possible received power, 5 UEs (dBm)'], '.1f')} dBm, the "
            "bound the dataset and the reconstructors are checked against."]


def dataset(results: Path) -> list[str]:
    d = load_json(results / "metrics" / "dataset.json")
    out = [f"{split}: {s['samples']} samples (slots), received power {num(s['min_dbm'], '.1f')} to "
           f"{num(s['max_dbm'], '.1f')} dBm, mean {num(s['mean_dbm'], '.1f')} dBm, std {num(s['std_db'], '.1f')} dB."
           for split, s in d.items()]
    tr, te = d["train"], d["test"]
    close = abs(tr["mean_dbm"] - te["mean_dbm"]) < 1.0 and abs(tr["std_db"] - te["std_db"]) < 0.5
    out.append(f"The test split's mean power is {num(abs(tr['mean_dbm'] - te['mean_dbm']), '.2f')} dB and its std "
               f"{num(abs(tr['std_db'] - te['std_db']), '.2f')} dB from the training split's: "
               + ("new draws of the same crossroad, not a shifted distribution." if close else "the splits differ."))
    return out


def recmae_training(results: Path) -> list[str]:
    m = load_json(results / "metrics" / "recmae.json")
    arch = m["model"]
    mse = ", ".join(f"{num(m[k]['mse_db2'], '.3f')} at ρ = {_pct(k)}" for k in _rho_keys(m))
    out = [f"RecMAE (D {arch['embed_dim']}, {arch['encoder_layers']} + {arch['decoder_layers']} layers, "
           f"{num(m['params_m'], '.2f')} M parameters, {arch['epochs']} epochs) reconstructs the test slots with an MSE "
           f"of {mse} dB² (Algorithm 1's inference patch ratio {m['r_patch_inference']})."]
    if m["best_r_patch_inference"] != m["r_patch_inference"]:
        out.append(f"Its error is lower with inference patch ratio {m['best_r_patch_inference']}; Table II keeps the "
                   "paper's Algorithm 1 and reports the other setting beside it.")
    return out


def baselines(results: Path) -> list[str]:
    r = load_json(results / "metrics" / "reconstruction.json")
    out = []
    for k in _rho_keys(r["recmae"]):
        ranked = sorted((v[k]["mse_db2"], NAMES.get(m, m)) for m, v in r.items() if m != "genie" and k in v)
        place = [n for _, n in ranked].index("RecMAE") + 1
        out.append(f"ρ = {_pct(k)}: " + " < ".join(f"{n} {num(v, '.3f')}" for v, n in ranked[:place])
                   + f" dB²: the paper's RecMAE ranks {place} of {len(ranked)} (genie-aided Kriging left out).")
    beats = [k for k in _rho_keys(r["recmae"]) if r["recmae"][k]["mse_db2"] < r["kriging"][k]["mse_db2"]]
    out.append(f"The paper's RecMAE beats Kriging at {len(beats)} of {len(_rho_keys(r['recmae']))} sensing ratios here: "
               "Table II's ranking does not reproduce at this budget (`results/paper_comparison.md` has each claim).")
    return out


def planning_reconstructor(results: Path) -> list[str]:
    e = load_json(results / "metrics" / "planning_reconstructor.json")["environment"]
    ranked = sorted((v["mse_db2"], NAMES.get(k, k)) for k, v in e.items())
    return ["On the planning environment's sensing layout (static sensors and UAV footprints, "
            f"{num(100 * next(iter(e.values()))['sensed_fraction'], '.1f')} % of the cells sensed), the reconstructors' MSE: "
            + ", ".join(f"{n} {num(v, '.2f')}" for v, n in ranked) + " dB².",
            "A planner's reward is the error of one of these reconstructions (`planning.reward_reconstructor`); "
            "notebook 06 compares the planners under the Table II model's (`stage1`, the paper's protocol) and TPS's."]


def planning(results: Path) -> list[str]:
    h = load_json(results / "metrics" / "planning_heuristics.json")
    out = []
    for reward, rows in h["quadrants"].items():
        ranked = sorted((v["cumulative_mse_db2"], NAMES.get(k, k)) for k, v in rows.items())
        out.append(f"Under the `{reward}` reward: " + ", ".join(f"{n} {num(v, '.2f')}" for v, n in ranked) + " dB².")
    for reward, f in h.get("floor", {}).items():
        out.append(f"The placement floor (`{reward}`, footprints placed against the truth each slot) is "
                   f"{num(f['cumulative_mse_db2'], '.2f')} dB²: no planner here can go below it (up to its search).")
    return out


def planner_training(results: Path, run: str) -> list[str]:
    m = load_json(results / "planners" / run / "metrics.json")
    tr, test = m["training"], m["test"]
    out = [f"{m['run']['planner_name']} ({run}) trained for {tr['episodes']} episodes; on the test episodes its cumulative "
           "MSE is " + ", ".join(f"{num(v['cumulative_mse_db2'], '.2f')} dB² under `{k}`" for k, v in test.items()) + "."]
    rows = load_json(results_input(results, "metrics/planning_heuristics.json")).get("quadrants", {})  # notebook 06's
    reward = m["run"]["reward"]
    if reward in rows and reward in test and (m["run"]["n_uavs"], m["run"]["static_spacing"]) == (4, 16):
        mine = test[reward]["cumulative_mse_db2"]
        below = [NAMES[k] for k, v in rows[reward].items() if mine < v["cumulative_mse_db2"]]
        out.append(f"In the main setting that is below {', '.join(below) if below else 'none of the heuristics'} "
                   "(notebook 06's numbers).")
    return out


def planning_comparison(results: Path) -> list[str]:
    p = load_json(results / "metrics" / "planning.json")["stage1"]
    learned = [k for k in ("madp", "cnn_attention", "cnn") if k in p]
    order = sorted(learned + ["random"], key=lambda k: p[k]["cumulative_mse_db2"])
    holds = order == ["madp", "cnn_attention", "cnn", "random"]
    out = ["Means over the training seeds (`stage1` reward): " + " < ".join(
        f"{NAMES[k]} {num(p[k]['cumulative_mse_db2'], '.2f')}" for k in order) + " dB²; the paper's order "
        f"MADP < CNN-Attention < CNN < Random {'holds' if holds else 'does not hold'}."]
    if "madp" in p and "oracle" in p:
        out.append(f"MADP takes {_share(p['madp'].get('room_captured'))} of the room from Random to the placement "
                   f"floor; the one-step oracle, which sees the truth, {_share(p['oracle'].get('room_captured'))}.")
    split = oracle_split(p)
    return out + ([split] if split else [])


def planning_settings(results: Path, reported: dict) -> list[str]:
    """reported: the paper's numbers (docs/paper_reported.yaml), for its Random / MADP ratio."""
    s = load_json(results / "studies" / "metrics" / "planning_settings.json")
    out, ratios = [], []
    for name, by_reward in s.items():
        r = by_reward.get("stage1")
        if r and "oracle_share" in r:
            rnd, floor = r["random"]["cumulative_mse_db2"], r["floor"]["cumulative_mse_db2"]
            ratios += [rnd / floor] if floor > 0 else []
            out.append(f"`{name}`: Random {num(rnd, '.1f')}, the placement floor {num(floor, '.1f')} dB²; the one-step "
                       f"oracle takes {_share(r['oracle_share'])} of that room.")
    paper = reported["fig_ex2_1_cumulative_mse"]
    need = paper["Random"] / paper["MADP"]
    if ratios:
        out.append(f"Random is at most {num(max(ratios), '.1f')} times the placement floor in these settings; the "
                   f"paper's Random is {num(need, '.1f')} times its MADP, so "
                   + ("no setting leaves that room." if max(ratios) < need else "some setting leaves that room."))
    return out


def ablations(results: Path) -> list[str]:
    a = load_json(results / "metrics" / "ablations.json")
    out = []
    for sweep, what in (("spacing", "static spacing"), ("uavs", "UAVs")):
        pts = [(k, v["stage1"]) for k, v in a[sweep].items() if "stage1" in v and v["stage1"].get("madp") is not None]
        out.append(f"MADP against {what}: " + ", ".join(f"{k}: {num(v['madp'], '.1f')}" for k, v in pts)
                   + " dB² (Random " + ", ".join(num(v["random"], ".1f") for _, v in pts) + ").")
    out.append(f"First {a['test_episodes']} test episodes, {a['episodes']} training episodes per run; "
               "`results/comparison/ablations.md` checks the paper's ratios.")
    return out


def recmae_scaling(results: Path) -> list[str]:
    s = load_json(results / "studies" / "metrics" / "recmae_scaling.json")
    out, widths = [], {}
    for key, f in s["fits"].items():  # d<width>_rho_<percent>
        width, rho = key.split("_rho_")
        widths.setdefault(width[1:], []).append((int(rho), f))
    for width, fits in widths.items():
        fits.sort(key=lambda x: -x[0])
        reach = " / ".join("never" if f.get("epochs_to_Kriging") is None else num(f["epochs_to_Kriging"], ".0f")
                           for _, f in fits)
        out.append(f"D {width}: the power law through the study's budgets reaches Kriging at {reach} epochs "
                   f"(ρ = {' / '.join(str(r) for r, _ in fits)} %).")
    long = sorted(((int(k.split("_rho_")[1]), v) for k, v in s.get("long_run", {}).items() if v["finished"]),
                  key=lambda x: -x[0])
    if long:
        e = long[0][1]["epochs"]
        below = sum(v["below_Kriging"] for _, v in long)
        out.append(f"The long run, {e} epochs: " + ", ".join(
            f"{num(v['measured_db2'], '.3f')} against Kriging's {num(v['Kriging_db2'], '.3f')} at ρ = {r} %" for r, v in long)
            + f" dB²: below Kriging at {below} of {len(long)} sensing ratios.")
        reach = " / ".join("never" if v.get("refit_epochs_to_Kriging") is None else num(v["refit_epochs_to_Kriging"], ".0f")
                           for _, v in long)
        early = [f"{r} %" for r, v in long if not v["below_Kriging"] and (v.get("refit_epochs_to_Kriging") or e + 1) <= e]
        out.append(f"Refitted with it, the power law reaches Kriging at {reach} epochs"
                   + (f"; at ρ = {', '.join(early)} that is before {e} epochs, where the run itself is above Kriging: "
                      "the refit is optimistic, the curve still bends." if early else f", beyond the {e} measured."))
    return out


def training_seeds(results: Path) -> list[str]:
    c = load_json(results / "studies" / "metrics" / "training_seeds.json")["claims"]
    out = [f"{x['variant']} against {x['baseline']} at ρ = {num(100 * x['rho'], '.0f')} %: {num(x['variant_db2'], '.3f')} "
           f"vs {num(x['baseline_db2'], '.3f')} dB², {'holds' if x['holds'] else 'does not hold'}"
           + (f" by {num(x['margin_in_std'], '.0f')} training-seed stds" if x["holds"] else "") + "." for x in c]
    return out


TAKEAWAYS: dict[str, Callable[..., list[str]]] = {
    "01_channel_model": channel_model, "02_dataset": dataset, "03_recmae_training": recmae_training,
    "04_baselines": baselines, "05_planning_reconstructor": planning_reconstructor, "06_planning": planning,
    "07_planner_training": planner_training, "08_planning_comparison": planning_comparison,
    "09_planning_settings": planning_settings, "10_ablations": ablations, "11_recmae_scaling": recmae_scaling,
    "12_training_seeds": training_seeds}


def what_this_shows(stage: str, results: str | Path, **kwargs) -> str:
    """The closing Markdown of notebook `stage`, from the results under `results` it has written."""
    if stage not in TAKEAWAYS:
        raise ValueError(f"stage={stage!r} has no takeaways: expected one of {sorted(TAKEAWAYS)}")
    return "\n".join(f"- {line}" for line in TAKEAWAYS[stage](Path(results), **kwargs))
