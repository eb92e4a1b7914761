"""What notebooks 06 and 08 compute and report: the heuristics and the ground-truth yardsticks on the test
episodes (06), the learned planners' runs gathered over seeds beside them (08), the paper's planning claims.

Every cumulative MSE is Σ_t E_t over the n_T slots (dB²), the mean over the test episodes and repeats.
"""
from __future__ import annotations

import copy

import numpy as np

from laeutils.planning.planners import GreedyInformative, Lawnmower, RandomMoves, StaticOnly, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.yardsticks import OneStepOracle, OpenLoop, placement_floor, room_share, room_text, search_open_loop

YARDSTICKS = ("oracle", "open_loop")  # not heuristics a UAV could fly: the oracle sees the truth, the open loop is searched


def with_planning(params: dict, **overrides) -> dict:
    """`params` with some `planning` values replaced (a formation, a reward reconstructor, ...)."""
    out = copy.deepcopy(params)
    out["planning"].update(overrides)
    return out


def floor_of(params: dict, env, episodes, progress: bool = True) -> dict:
    """The placement floor with the `planning` section's search settings."""
    pl = params["planning"]
    return placement_floor(env, episodes, pl["floor_candidate_step"], pl["floor_refine_radius"],
                           pl["floor_refine_sweeps"], progress)


def floor_search(fl: dict) -> str:
    """The floor's search in words: "candidates every 16 cells + start cells, refined ±2 cells × 3 sweeps"."""
    refined = (f", refined ±{fl['refine_radius']} cells × {fl['refine_sweeps']} sweeps"
               if fl.get("refine_radius") and fl.get("refine_sweeps") else "")
    return f"candidates every {fl['candidate_step']} cells + start cells{refined}"


def heuristics() -> list:
    """The heuristic planners, in table order."""
    return [RandomMoves(), Lawnmower(), GreedyInformative(), StaticOnly()]


def evaluate_heuristics(params: dict, maps: np.ndarray, data, formations: dict, kinds, oracle_kinds,
                        progress: bool = True, train_maps: np.ndarray | None = None) -> dict:
    """{(formation, reward, slug): evaluate_planner dict} for the heuristics under every reward in `kinds`
    and the one-step oracle under `oracle_kinds`, from each named start. Only Random draws random numbers:
    the others (lawnmower, greedy, static, oracle) are deterministic and run once (std 0).
    train_maps: also the open-loop yardstick under `oracle_kinds` from the first start (its moves searched on the
    first planning.open_loop_episodes training episodes; 0 = none)."""
    pl, out = params["planning"], {}
    episodes = np.arange(len(maps))
    for f, (setting, spec) in enumerate(formations.items()):
        for kind in kinds:
            p = with_planning(params, init_positions=spec, reward_reconstructor=kind)
            env = make_env(p, maps, kind, data)
            planners = heuristics() + ([OneStepOracle()] if kind in oracle_kinds else [])
            if train_maps is not None and f == 0 and kind in oracle_kinds and pl["open_loop_episodes"] > 0:
                search = np.arange(min(pl["open_loop_episodes"], len(train_maps)))
                planners.append(OpenLoop(search_open_loop(make_env(p, train_maps, kind, data), search, progress)))
            for planner in planners:
                repeats = pl["repeats"] if isinstance(planner, RandomMoves) else 1
                out[(setting, kind, planner.slug)] = evaluate_planner(planner, env, episodes, repeats, pl["seed"], progress)
                out[(setting, kind, planner.slug)]["name"] = planner.name
    return out


def placement_floors(params: dict, maps: np.ndarray, data, kinds, progress: bool = True) -> dict:
    """{reward: placement_floor dict} on the test episodes (footprints anywhere: independent of the start)."""
    out = {}
    for kind in kinds:
        env = make_env(with_planning(params, reward_reconstructor=kind), maps, kind, data)
        out[kind] = floor_of(params, env, np.arange(len(maps)), progress)
    return out


def heuristic_rows(results: dict, floors: dict) -> list[dict]:
    """Table rows: start, reward, planner, cumulative MSE, std over repeats, first and last slot, room captured."""
    rows = []
    for (setting, kind, slug), res in results.items():
        rnd, floor = results[(setting, kind, "random")]["cumulative_mse_mean"], floors.get(kind)
        rows.append({"start": setting, "reward_reconstructor": kind, "planner": res["name"],
                     "cumulative_mse_db2": res["cumulative_mse_mean"], "std_over_repeats": res["cumulative_mse_std"],
                     "first_slot_mse_db2": float(res["per_slot_mse"][:, :, 0].mean()),
                     "last_slot_mse_db2": float(res["per_slot_mse"][:, :, -1].mean()),
                     "room_captured": room_share(rnd, res["cumulative_mse_mean"], floor["cumulative_mse_mean"])
                     if floor else None})
    for kind, fl in floors.items():
        rows.append({"start": "anywhere", "reward_reconstructor": kind,
                     "planner": f"Placement floor (ground truth, {floor_search(fl)})",
                     "cumulative_mse_db2": fl["cumulative_mse_mean"], "std_over_repeats": 0.0,
                     "first_slot_mse_db2": float(fl["per_slot_mse"][:, 0].mean()),
                     "last_slot_mse_db2": float(fl["per_slot_mse"][:, -1].mean()), "room_captured": 1.0})
    return rows


def heuristic_metrics(results: dict, floors: dict) -> dict:
    """{start: {reward: {slug: {cumulative_mse_db2, std}}}, "floor": {reward: {cumulative_mse_db2, candidate_step}}}."""
    out: dict = {}
    for (setting, kind, slug), res in results.items():
        out.setdefault(setting, {}).setdefault(kind, {})[slug] = {"cumulative_mse_db2": res["cumulative_mse_mean"],
                                                                  "std": res["cumulative_mse_std"]}
    out["floor"] = {kind: {"cumulative_mse_db2": fl["cumulative_mse_mean"], "candidate_step": fl["candidate_step"]}
                    for kind, fl in floors.items()}
    return out


# --- notebook 08: the learned planners beside the heuristics ----------------------------------------
def learned_by_planner(run_metrics: dict, n_uavs: int, static_spacing, episodes: int) -> dict:
    """Runs of one configuration (UAVs, static spacing, training episodes) grouped by (planner slug, training reward):
    {(slug, train_reward): {"name", "runs": [names], "test": {reward: [cumulative MSE per seed]}, "train_s": [...]}}."""
    out: dict = {}
    for name, m in run_metrics.items():
        r = m["run"]
        if r["n_uavs"] != n_uavs or r["static_spacing"] != static_spacing or m["training"]["episodes"] != episodes:
            continue
        g = out.setdefault((r["planner"], r["reward"]), {"name": r["planner_name"], "runs": [], "test": {}, "train_s": []})
        g["runs"].append(name)
        g["train_s"].append(m["training"]["train_s"])
        for kind, t in m["test"].items():
            g["test"].setdefault(kind, []).append(t["cumulative_mse_db2"])
    return out


def runs_of(params: dict, planner: str, reward: str, n_uavs: int, static_spacing, episodes: int) -> list[str]:
    """Names of the `planner_runs` entries of one planner, training reward and configuration, in params order."""
    from laeutils.params import run_episodes

    return [name for name, r in params["planner_runs"].items()
            if r["planner"] == planner and r["reward"] == reward and r["n_uavs"] == n_uavs
            and r["static_spacing"] == static_spacing and run_episodes(params, r) == episodes]


def _mean_std(v) -> tuple[float, float]:
    v = np.asarray(v, float)
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0


def comparison_rows(learned: dict, heur: dict, start: str, kinds) -> list[dict]:
    """One row per planner (learned: mean ± std over seeds; heuristics: ± over repeats) with the cumulative MSE and
    the share of the room to the placement floor under each reward reconstructor."""
    rows = []
    for (slug, train_kind), g in learned.items():
        row = {"planner": f"{g['name']} (trained on {train_kind})", "seeds": len(g["runs"])}
        for kind in kinds:
            mean, std = _mean_std(g["test"][kind])
            row[f"{kind}_db2"], row[f"{kind}_std"] = mean, std
            row[f"{kind}_room"] = room_share(heur[start][kind]["random"]["cumulative_mse_db2"], mean,
                                                heur["floor"][kind]["cumulative_mse_db2"])
        rows.append(row)
    names = {"random": "Random", "lawnmower": "Lawnmower", "greedy": "Greedy informative", "static": "Static UAVs",
             "oracle": "One-step oracle (ground truth)", "open_loop": "Open loop (best fixed moves, training split)"}
    for slug, label in names.items():
        if slug in YARDSTICKS and not any(slug in heur[start][kind] for kind in kinds):
            continue  # a yardstick this run did not compute (open_loop_episodes 0)
        row = {"planner": label, "seeds": 0}
        for kind in kinds:
            h = heur[start][kind].get(slug, {})
            mean = h.get("cumulative_mse_db2")
            row[f"{kind}_db2"], row[f"{kind}_std"] = mean, h.get("std")
            row[f"{kind}_room"] = room_share(heur[start][kind]["random"]["cumulative_mse_db2"], mean,
                                        heur["floor"][kind]["cumulative_mse_db2"])
        rows.append(row)
    row = {"planner": "Placement floor (ground truth)", "seeds": 0}
    for kind in kinds:
        row[f"{kind}_db2"], row[f"{kind}_std"], row[f"{kind}_room"] = heur["floor"][kind]["cumulative_mse_db2"], 0.0, 1.0
    rows.append(row)
    return rows


def _verdict(ok: bool) -> str:
    return "holds" if ok else "does not hold"


def planning_claims(learned: dict, heur: dict, start: str, reported: dict, kind: str = "stage1") -> list[str]:
    """The paper's Fig. ex2_1 claims checked from our numbers under the `kind` reward (the paper's protocol: stage1)."""
    rep = reported["fig_ex2_1_cumulative_mse"]
    ours = {slug: _mean_std(g["test"][kind])[0] for (slug, tk), g in learned.items() if tk == kind}
    rnd = heur[start][kind]["random"]["cumulative_mse_db2"]
    lines = []
    if not {"madp", "cnn_attention", "cnn"} <= set(ours):
        return [f"- (the claims need MADP, CNN-Attention and CNN trained on the {kind} reward)"]
    m, a, c = ours["madp"], ours["cnn_attention"], ours["cnn"]
    lines.append(f"- MADP < CNN-Attention < CNN < Random (the paper: {rep['MADP']:.2f} < {rep['CNN-Attention']:.2f} < "
                 f"{rep['CNN']:.2f} < {rep['Random']:.2f}) — {_verdict(m < a < c < rnd)} "
                 f"(ours: MADP {m:.2f}, CNN-Attention {a:.2f}, CNN {c:.2f}, Random {rnd:.2f} dB²).")
    for other, label in ((c, "CNN"), (a, "CNN-Attention")):
        paper = (rep[label] - rep["MADP"]) / rep[label]
        ours = (other - m) / other
        lines.append(f"- MADP reduces the cumulative MSE vs {label} by {paper:.2%} in the paper — ours {ours:+.2%} "
                     f"({_verdict(ours >= paper)}: holds if ours is at least the paper's; "
                     "reduction = (other − MADP) / other).")
    ratio_p = rep["Random"] / rep["MADP"]
    lines.append(f"- Random ≈ {ratio_p:.1f}× MADP in the paper — ours {rnd / m:.2f}× "
                 f"({_verdict(rnd / m >= 0.8 * ratio_p)} within 20 %).")
    best_h = min(v["cumulative_mse_db2"] for s, v in heur[start][kind].items() if s not in YARDSTICKS)
    orc = heur[start][kind].get("oracle", {}).get("cumulative_mse_db2", float("nan"))
    floor = heur["floor"][kind]["cumulative_mse_db2"]
    room = room_share(rnd, m, floor)
    share = (f"MADP captures {room:.0%} of the room from Random to the placement floor ({floor:.2f} dB²)" if room is not None
             else f"the placement floor ({floor:.2f} dB²) is not below Random: no room to share")
    lines.append(f"- (target, not the paper's) MADP below every heuristic ({best_h:.2f}) and the one-step oracle "
                 f"({orc:.2f}) — {_verdict(m < best_h and m < orc)}; {share}; at least half of it — "
                 f"{_verdict(room is not None and room >= 0.5)}.")
    if "open_loop" in heur[start][kind]:
        ol = heur[start][kind]["open_loop"]["cumulative_mse_db2"]
        lines.append(f"- (target, not the paper's) MADP below the open-loop yardstick ({ol:.2f} dB²: the best fixed moves, "
                     f"flown whatever the UAVs observe) — {_verdict(m < ol)}: a policy below it uses what it observes.")
    lines.append(f"- The paper's MADP {rep['MADP']:.2f} dB² is {'below' if rep['MADP'] < floor else 'above'} our placement "
                 f"floor ({floor:.2f} dB²), which bounds every planner in this environment from below (up to its search).")
    return lines


def paper_fig_ex2_1(reported: dict) -> dict:
    """The paper's Fig. ex2_1 cumulative MSE (dB²) by our planner names (docs/paper_reported.yaml)."""
    rep = reported["fig_ex2_1_cumulative_mse"]
    return {"MADP": rep["MADP"], "MADDPG-CNN-Attention": rep["CNN-Attention"], "MADDPG-CNN": rep["CNN"], "Random": rep["Random"]}


def _key(slug: str, train_kind: str) -> str:
    """Metric key of a learned planner: its slug, with the training reward appended unless it is stage1."""
    return slug if train_kind == "stage1" else f"{slug}_{train_kind}"


def planning_metrics(learned: dict, heur: dict, start: str, kinds) -> dict:
    """results/metrics/planning.json: {reward: {planner: {cumulative_mse_db2, std, room_captured[, seeds]}}, "training": ...}
    with short keys (madp, cnn_attention, cnn, madp_tuned = MADP trained on the tuned reward, random, ..., oracle, floor)."""
    out: dict = {}
    for kind in kinds:
        rnd, floor = heur[start][kind]["random"]["cumulative_mse_db2"], heur["floor"][kind]["cumulative_mse_db2"]
        d = {}
        for (slug, train), g in learned.items():
            mean, std = _mean_std(g["test"][kind])
            d[_key(slug, train)] = {"cumulative_mse_db2": mean, "std": std, "seeds": len(g["runs"]),
                                    "room_captured": room_share(rnd, mean, floor)}
        for slug, h in heur[start][kind].items():
            d[slug] = {"cumulative_mse_db2": h["cumulative_mse_db2"], "std": h["std"],
                       "room_captured": room_share(rnd, h["cumulative_mse_db2"], floor)}
        d["floor"] = {"cumulative_mse_db2": floor, "std": 0.0, "room_captured": 1.0}
        out[kind] = d
    out["training"] = {_key(slug, train): {"train_s": float(np.mean(g["train_s"])), "seeds": len(g["runs"])}
                       for (slug, train), g in learned.items()}
    return out


def training_curves(learned: dict, planners_dir, train_kind: str = "stage1") -> dict:
    """{planner name: [one learning curve (list of rows) per seed]} from results/planners/<run>/curve.csv."""
    from pathlib import Path

    return {g["name"]: [read_curve(Path(planners_dir) / name / "curve.csv") for name in g["runs"]]
            for (slug, train), g in learned.items() if train == train_kind}


def read_curve(path) -> list[dict]:
    """One run's learning curve (results/planners/<run>/curve.csv) as rows of floats (empty cells left out)."""
    import csv

    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items() if v not in ("", "None")} for row in csv.DictReader(f)]


def render_planning_comparison(params: dict, rows: list[dict], learned: dict, heur: dict, start: str, reported: dict,
                               kinds) -> str:
    """results/comparison/planning.md: Fig. ex2_1's numbers beside the paper's and its claims checked."""
    pt, pl = params["planner_training"], params["planning"]
    paper = paper_fig_ex2_1(reported)
    table = []
    for r in rows:
        base = r["planner"].split(" (trained")[0]
        trained_on = r["planner"].split("(trained on ")[1].rstrip(")") if "(trained on" in r["planner"] else ""
        entry = {"planner": r["planner"], "seeds": r["seeds"]}
        for kind in kinds:
            v, s = r[f"{kind}_db2"], r[f"{kind}_std"]
            entry[f"{kind} (dB²)"] = "–" if v is None else (f"{v:.2f}" if r["seeds"] == 1 else f"{v:.2f} ± {s:.2f}")
            entry[f"{kind} room"] = room_text(r[f"{kind}_room"])
        entry["paper (dB²)"] = f"{paper[base]:.2f}" if base in paper and trained_on in ("stage1", "") else ""
        table.append(entry)
    cols = list(table[0])
    md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)] + ["| " + " | ".join(str(e[c]) for c in cols) + " |"
                                                                      for e in table]
    lines = ["# Fig. ex2_1 beside the paper (planning)", "",
             f"Generated by notebook 08 (profile `{params['profile']}`) from the runs of notebook 07 and the heuristics "
             "and yardsticks of notebook 06; do not edit by hand. Cumulative MSE Σ_t E_t over the "
             f"{params['dataset']['slots_per_episode']} slots (dB²) on the {params['dataset']['test_episodes']} test episodes "
             f"× {pl['repeats']} repeats (one run for the deterministic planners), {pl['n_uavs']} UAVs starting at "
             f"`{start}`, static spacing "
             f"{pl['static_spacing']} cells, moves of ±{pl['max_move']} cells per slot; learned planners trained for "
             f"{pt['episodes']} episodes (the paper: 2000), mean ± std over seeds. `stage1` is the paper's protocol "
             "(the reward's reconstructor is the Table II RecMAE), `tuned` the planning-tuned RecMAE of notebook 05. "
             "`room`: (Random − planner) / (Random − placement floor).", "", *md, "",
             "## The paper's planning claims in our runs (stage1 reward)", "",
             *planning_claims(learned, heur, start, reported, "stage1"), ""]
    return "\n".join(lines)
