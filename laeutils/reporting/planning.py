"""Stage 2 in words: Fig. ex2_1 beside the paper and its claims (notebook 08), where planning matters (09) and the
ablations, Figs. ex2_2 / ex2_3 (10). Each function reads the rows and results the science modules return."""
from __future__ import annotations

import numpy as np

from laeutils.core.names import PLANNERS
from laeutils.planning.evaluation import YARDSTICKS, mean_std
from laeutils.planning.yardsticks import MIN_ROOM, room_share
from laeutils.reporting.paper import paper_fig_ex2_1
from laeutils.reporting.takeaways import oracle_split
from laeutils.reporting.text import md_table, num, room_text, verdict

NAMES = {s: PLANNERS[s] for s in ("madp", "random", "greedy", "static", "oracle", "floor")}


def run_metrics(run: str, name: str, spec: dict, trained: dict, evals: dict) -> dict:
    """Notebook 07's results/planners/<run>/metrics.json: the run (its planner_runs entry), its training (from
    runs.train_run's dict: episodes, train_s, threads and the log's speeds and last returns) and its test
    evaluation under each reward reconstructor (runs.evaluate_saved's dict)."""
    log = trained["log"]
    return {
        "run": {"name": run, "planner_name": name, **spec},
        "training": {"episodes": trained["episodes"], "train_s": trained["train_s"],
                     "s_per_episode": trained["train_s"] / trained["episodes"], "threads": trained["threads"],
                     "slot_steps_per_s": float(np.mean([r["charts/slot_steps_per_s"] for r in log])),
                     "updates_per_s": float(np.mean([r["charts/updates_per_s"] for r in log])),
                     "final_return": float(np.mean([r["charts/episodic_return"] for r in log[-5:]]))},
        "test": {kind: {"cumulative_mse_db2": res["cumulative_mse_mean"], "std_over_repeats": res["cumulative_mse_std"],
                        "per_slot_mse_db2": res["per_slot_mse"].mean(axis=(0, 1)).tolist()} for kind, res in evals.items()},
    }


def planning_claims(learned: dict, heur: dict, start: str, reported: dict, kind: str = "stage1") -> list[str]:
    """The paper's Fig. ex2_1 claims checked from our numbers under the `kind` reward (the paper's protocol: stage1)."""
    rep = reported["fig_ex2_1_cumulative_mse"]
    ours = {slug: mean_std(g["test"][kind])[0] for (slug, tk), g in learned.items() if tk == kind}
    rnd = heur[start][kind]["random"]["cumulative_mse_db2"]
    lines = []
    if not {"madp", "cnn_attention", "cnn"} <= set(ours):
        return [f"- (the claims need MADP, CNN-Attention and CNN trained on the {kind} reward)"]
    m, a, c = ours["madp"], ours["cnn_attention"], ours["cnn"]
    lines.append(f"- MADP < CNN-Attention < CNN < Random (the paper: {rep['MADP']:.2f} < {rep['CNN-Attention']:.2f} < "
                 f"{rep['CNN']:.2f} < {rep['Random']:.2f}) — {verdict(m < a < c < rnd)} "
                 f"(ours: MADP {m:.2f}, CNN-Attention {a:.2f}, CNN {c:.2f}, Random {rnd:.2f} dB²).")
    for other, label in ((c, "CNN"), (a, "CNN-Attention")):
        paper = (rep[label] - rep["MADP"]) / rep[label]
        ours = (other - m) / other
        lines.append(f"- MADP reduces the cumulative MSE vs {label} by {paper:.2%} in the paper — ours {ours:+.2%} "
                     f"({verdict(ours >= paper)}: holds if ours is at least the paper's; "
                     "reduction = (other − MADP) / other).")
    ratio_p = rep["Random"] / rep["MADP"]
    lines.append(f"- Random ≈ {ratio_p:.1f}× MADP in the paper — ours {rnd / m:.2f}× "
                 f"({verdict(rnd / m >= 0.8 * ratio_p)} within 20 %).")
    best_h = min(v["cumulative_mse_db2"] for s, v in heur[start][kind].items() if s not in YARDSTICKS)
    orc = heur[start][kind].get("oracle", {}).get("cumulative_mse_db2", float("nan"))
    floor = heur["floor"][kind]["cumulative_mse_db2"]
    room = room_share(rnd, m, floor)
    share = (f"MADP captures {room:.0%} of the room from Random to the placement floor ({floor:.2f} dB²)" if room is not None
             else f"the placement floor ({floor:.2f} dB²) is not below Random: no room to share")
    lines.append(f"- (target, not the paper's) MADP below every heuristic ({best_h:.2f}) and the one-step oracle "
                 f"({orc:.2f}) — {verdict(m < best_h and m < orc)}; {share}; at least half of it — "
                 f"{verdict(room is not None and room >= 0.5)}.")
    if "open_loop" in heur[start][kind]:
        ol = heur[start][kind]["open_loop"]["cumulative_mse_db2"]
        lines.append(f"- (target, not the paper's) MADP below the open-loop yardstick ({ol:.2f} dB²: the best fixed moves, "
                     f"flown whatever the UAVs observe) — {verdict(m < ol)}: a policy below it uses what it observes.")
        split = oracle_split(heur[start][kind])
        if split:
            lines.append(f"- (yardsticks, not the paper's) {split}")
    lines.append(f"- The paper's MADP {rep['MADP']:.2f} dB² is {'below' if rep['MADP'] < floor else 'above'} our placement "
                 f"floor ({floor:.2f} dB²), which bounds every planner in this environment from below (up to its search).")
    return lines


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
    md = md_table(table)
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


def settings_claims(rows: list[dict], reported: dict) -> list[str]:
    """Per reward: where the room is largest, how much of it the oracle takes, and whether any regime could show
    the paper's Random ≈ 7× MADP (it needs Random / floor ≥ that ratio: the floor bounds every planner)."""
    rep = reported["fig_ex2_1_cumulative_mse"]
    ratio = rep["Random"] / rep["MADP"]
    lines = []
    for kind in dict.fromkeys(r["reward_reconstructor"] for r in rows):
        rs = [r for r in rows if r["reward_reconstructor"] == kind]
        best, main = max(rs, key=lambda r: r["room_share_of_random"]), next(r for r in rs if r["main"])
        shares = [r["oracle_share"] for r in rs if r["oracle_share"] is not None]
        reach = [f"{r['varied']} {r['value']}" for r in rs if r["random_over_floor"] >= ratio]
        oracle = (f"where there is room (≥ {MIN_ROOM:.0%} of Random) the one-step oracle takes {min(shares):.0%}–"
                  f"{max(shares):.0%} of it" if shares else f"no setting leaves room of {MIN_ROOM:.0%} of Random")
        paper = (f"reachable with {', '.join(reach)}" if reach
                 else f"reached in no regime (largest {max(r['random_over_floor'] for r in rs):.2f}×)")
        below = [f"{r['varied']} {r['value']}" for r in rs if min(r["oracle_db2"], r["greedy_db2"]) < r["floor_db2"]]
        caveat = (f" The placement floor (a greedy search over a coarse grid of candidate cells) is no bound where a "
                  f"planner gets below it: {', '.join(below)}." if below else "")
        lines.append(f"- `{kind}` reward: the room (Random − floor) is {main['room_share_of_random']:.0%} of Random in "
                     f"the main setting ({main['room_db2']:.2f} dB²) and largest with {best['varied']} = {best['value']} "
                     f"({best['room_share_of_random']:.0%}, {best['room_db2']:.2f} dB²); {oracle}. The paper's Random ≈ "
                     f"{ratio:.1f}× MADP needs Random / floor ≥ {ratio:.1f}: {paper}.{caveat}")
    return lines


def render_settings(params: dict, rows: list[dict], claims: list[str]) -> str:
    """results/studies/comparison/planning_settings.md: the room per setting and whether any regime allows the paper's numbers."""
    pl, ps = params["planning"], params["planning_settings"]
    n = ps["test_episodes"] or params["dataset"]["test_episodes"]
    table = md_table(rows, {"varied": lambda r: r["varied"], "value": lambda r: f"{r['value']}{' (main)' if r['main'] else ''}",
                       "reward": lambda r: r["reward_reconstructor"], "Random (dB²)": lambda r: num(r["random_db2"]),
                       "Greedy": lambda r: num(r["greedy_db2"]), "oracle": lambda r: num(r["oracle_db2"]),
                       "floor": lambda r: num(r["floor_db2"]), "room / Random": lambda r: num(r["room_share_of_random"], ".0%"),
                       "Greedy's share": lambda r: num(r["greedy_share"], ".0%"),
                       "oracle's share": lambda r: num(r["oracle_share"], ".0%"),
                       "Random / floor": lambda r: num(r["random_over_floor"]) + "×"})
    return "\n".join([
        "# Where planning matters (settings the paper leaves open)", "",
        f"Generated by notebook 09 (profile `{params['profile']}`); do not edit by hand. No training: Random, Greedy, the "
        f"one-step oracle ({ps['oracle_moves_per_axis']} × {ps['oracle_moves_per_axis']} moves spread over ±max_move) "
        f"and the placement floor (candidates every {pl['floor_candidate_step']} cells) on the first {n} test episodes, "
        f"{pl['n_uavs']} UAVs, static spacing {pl['static_spacing']}; one setting varied at a time around the main one "
        f"(start `{pl['init_positions']}`, ±{pl['max_move']} cells per slot, {pl['uav_footprint']} × {pl['uav_footprint']} "
        "footprint). Cumulative MSE Σ_t E_t (dB²).", "", *table, "",
        "## What it says", "", *claims, "",
        f"The main runs keep start `{pl['init_positions']}`, ±{pl['max_move']} cells and a {pl['uav_footprint']} × "
        f"{pl['uav_footprint']} footprint: the paper's Section V-B states the move limit and the footprint, and from the "
        "quadrant centres Random under the paper's reward is closest to the paper's Random (the start is not stated).", ""])


def ablation_claims(rows: list[dict], reported: dict, kind: str = "stage1") -> list[str]:
    """Monotone in the static spacing and in the UAV count; the paper's ratios (none / 16, 1 UAV / 4 UAVs)."""
    get = lambda sweep, value, col: next((r[col] for r in rows if r["sweep"] == sweep and r["value"] == value  # noqa: E731
                                          and r["reward_reconstructor"] == kind), None)
    lines = []
    for sweep, words, order in (("spacing", "denser static sensors", "spacing"), ("uavs", "more UAVs", "UAV count")):
        rs = [r for r in rows if r["sweep"] == sweep and r["reward_reconstructor"] == kind]
        v = [r["madp_db2"] for r in rs]
        falls = all(a > b for a, b in zip(v, v[1:])) if sweep == "uavs" else all(a < b for a, b in zip(v, v[1:]))
        rnd = [r["random_db2"] for r in rs]
        rnd_falls = all(a > b for a, b in zip(rnd, rnd[1:])) if sweep == "uavs" else all(a < b for a, b in zip(rnd, rnd[1:]))
        fig = "ex2_2" if sweep == "spacing" else "ex2_3"
        lines.append(f"- MADP's cumulative MSE falls monotonically with {words} (the paper's Fig. {fig}) "
                     f"— {verdict(falls)} (ours by {order} " + ", ".join(f"{r['value']}: {r['madp_db2']:.2f}" for r in rs)
                     + f" dB²; Random: {verdict(rnd_falls)}).")
    rep_s, rep_u = reported["fig_ex2_2_static_spacing"], reported["fig_ex2_3_uav_count"]
    for sweep, hi, lo, paper, what in (("spacing", "none", "16", rep_s["none"] / rep_s[16], "no static sensors vs spacing 16"),
                                       ("uavs", "1", "4", rep_u[1] / rep_u[4], "1 UAV vs 4 UAVs")):
        m_hi, m_lo = get(sweep, hi, "madp_db2"), get(sweep, lo, "madp_db2")
        if m_hi is None or m_lo is None:
            lines.append(f"- {what}: the paper's {paper:.1f}× — not checked (a configuration is missing from the runs).")
            continue
        ours = m_hi / m_lo
        ctx = ", ".join(f"{NAMES[s]} {get(sweep, hi, f'{s}_db2') / get(sweep, lo, f'{s}_db2'):.2f}×"
                        for s in ("random", "oracle", "floor") if get(sweep, hi, f"{s}_db2") is not None)
        lines.append(f"- MADP, {what}: ≈ {paper:.1f}× in the paper — ours {ours:.2f}× ({verdict(abs(ours / paper - 1) <= 0.2)} "
                     f"within 20 %; the same ratio for {ctx}).")
    return lines


YARDSTICK_COLUMNS = {"random": "Random", "greedy": "Greedy", "static": "Static UAVs", "oracle": "oracle",
                     "floor": "floor"}


def render_ablations(params: dict, rows: list[dict], claims: list[str]) -> str:
    """results/comparison/ablations.md: Figs. ex2_2 / ex2_3 beside the paper's and the claims checked."""
    ab, pl = params["ablations"], params["planning"]
    n = ab["test_episodes"] or params["dataset"]["test_episodes"]
    episodes = ab["episodes"] or params["planner_training"]["episodes"]
    seeds = sorted({r["seeds"] for r in rows})
    parts = []
    for sweep, title in (("spacing", f"Fig. ex2_2: static spacing (cells), {ab['spacing_sweep_uavs']} UAVs"),
                         ("uavs", f"Fig. ex2_3: UAVs, spacing {ab['uav_sweep_spacing']}")):
        rs = [r for r in rows if r["sweep"] == sweep]
        columns = {"value": lambda r: r["value"], "reward": lambda r: r["reward_reconstructor"],
                   "MADP (dB²)": lambda r: num(r["madp_db2"]) + (f" ± {r['madp_std']:.2f}" if r["seeds"] > 1 else ""),
                   "paper MADP": lambda r: num(r["paper_madp_db2"])}
        columns.update({head: (lambda r, s=slug: num(r[f"{s}_db2"])) for slug, head in YARDSTICK_COLUMNS.items()
                        if slug in ab["yardsticks"]})
        if "floor" in ab["yardsticks"]:
            columns["MADP room"] = lambda r: room_text(r["madp_room"])
        parts += [f"### {title}", "", *md_table(rs, columns), ""]
    return "\n".join([
        "# Figs. ex2_2 and ex2_3 beside the paper (ablations)", "",
        f"Generated by notebook 10 (profile `{params['profile']}`); do not edit by hand. MADP trained on the "
        f"`{ab['reward']}` reward for {episodes} episodes (the paper: 2000), {'/'.join(map(str, seeds))} seed(s) per "
        f"configuration; every planner and yardstick on the first {n} test episodes × {pl['repeats']} repeats (one run "
        "for the deterministic ones), start `" + str(pl["init_positions"]) + "` (the first M cells for M < 4 UAVs). "
        f"Cumulative MSE Σ_t E_t (dB²); `room`: (Random − MADP) / (Random − placement floor), – where the room is "
        f"below {MIN_ROOM:.0%} of Random." + ("" if {"oracle", "floor"} <= set(ab["yardsticks"]) else
        f" This profile evaluates {', '.join(ab['yardsticks'])} beside MADP (`ablations.yardsticks`): the one-step "
        "oracle and the placement floor per configuration are the paper profile's."), "", *parts,
        f"## The paper's ablation claims in our runs ({ab['reward']} reward)", "", *claims, ""])
