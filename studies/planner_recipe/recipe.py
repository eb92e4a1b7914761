"""What each change of the learned planners' trainer buys (issue 24 item 2): runs of the full recipe beside runs
with one change undone, read from planner_recipe.py's file (results/planner_recipe_<reward>.json here).

A run's key is "<planner>/<variant>[/<key>=<value> ...]/episodes_<E>/s<seed>", its variant "recipe" or
"without_<change>" (the change's `planner_training` value set back to the one in CHANGES). A cumulative MSE is Σ_t E_t
over the n_T slots (dB²) on the file's test episodes, the mean over the planning repeats.

    leave_one_out_rows(runs, planner, episodes)   one row per variant: mean ± std over seeds, Δ against the recipe
    render_leave_one_out(out, planner, episodes)  the Markdown report
"""
from __future__ import annotations

import numpy as np

from laeutils.reporting.text import md_table, num

# planner_training key: (what the recipe does, what the `without_` run does instead: planner_recipe.UNDO)
CHANGES = {
    "twin_critics": ("twin critics, the smaller target (TD3)", "one critic"),
    "policy_delay": ("the actor updated every 2nd critic update (TD3)", "every update"),
    "target_noise": ("target policy smoothing, noise 0.2 clipped at 0.5 (TD3)", "no target noise"),
    "max_grad_norm": ("gradient norms clipped at 1", "no clipping"),
    "pretanh_penalty": ("a penalty 0.1 on the pre-tanh excess over atanh(0.8)", "no penalty"),
    "reward_baseline": ("the learning reward −(E_t − E_t^Static)/s", "the reward 30 − E_t"),
    "position_inputs": ("every UAV's coordinates in the actors' and critics' inputs", "the pooled maps only"),
    "actor_starts": ("a critic-only warm-up (the actor learns from transition 1024 on)", "the actor from the start"),
    "explore_sigma_min": ("an exploration floor σ_min 0.15 (crosses the rounding thresholds)", "σ_min 0.02"),
}
# a run's --set override in words ({}: its value)
TAGS = {"bc_weight": "with Diffusion-QL's denoising loss on replayed actions, η = {}"}


def _parse(key: str) -> tuple[str, str, int, int] | None:
    """"madp/without_x/bc_weight=0.1/episodes_1000/s0" -> ("madp", "without_x/bc_weight=0.1", 1000, 0)."""
    parts = key.split("/")
    if len(parts) < 4 or not parts[-2].startswith("episodes_") or not parts[-1].startswith("s"):
        return None
    return parts[0], "/".join(parts[1:-2]), int(parts[-2].removeprefix("episodes_")), int(parts[-1][1:])


def _label(variant: str) -> str:
    head, *tags = variant.split("/")
    if head == "recipe":
        text = "the recipe (every change)"
    else:
        change = head.removeprefix("without_")
        text = f"without {CHANGES[change][0]}: {CHANGES[change][1]}" if change in CHANGES else head
    return text + "".join(f", {_tag(t)}" for t in tags)


def _tag(tag: str) -> str:
    """A `--set` override in words where TAGS has it ("bc_weight=0.1" -> "with ... η = 0.1 (`bc_weight=0.1`)")."""
    key, _, value = tag.partition("=")
    return f"{TAGS[key].format(value)} (`{tag}`)" if key in TAGS else f"`{tag}`"


def leave_one_out_rows(runs: dict, planner: str, episodes: int) -> list[dict]:
    """One row per variant of `planner` trained for `episodes` (the recipe first, then as the file has them):
    seeds, test cumulative MSE mean and std over seeds (dB²), Δ = variant − recipe (dB²; > 0: undoing the change
    costs, so the change helps), whether |Δ| exceeds 2 pooled seed stds, and the last iterations' saturated share
    and the move std across test episodes (cells), each a mean over seeds."""
    groups: dict[str, list[dict]] = {}
    for key, run in runs.items():
        parsed = _parse(key)
        if parsed and parsed[0] == planner and parsed[2] == episodes:
            groups.setdefault(parsed[1], []).append(run)
    if "recipe" not in groups:
        raise ValueError(f"no run of {planner!r} with the recipe at {episodes} episodes in the file: "
                         f"variants found {sorted(groups)}")
    rows = []
    for variant in ["recipe", *[v for v in groups if v != "recipe"]]:
        g = groups[variant]
        mse = np.array([r["test_cumulative_mse_db2"] for r in g], float)
        sat = [r.get("final_diagnostics", {}).get("diagnostics/saturated_share") for r in g]
        rows.append({"variant": variant, "label": _label(variant), "seeds": len(g), "mean_db2": float(mse.mean()),
                     "std_db2": float(mse.std(ddof=1)) if len(mse) > 1 else None,
                     "saturated_share": float(np.mean(sat)) if all(s is not None for s in sat) else None,
                     "move_std_cells": float(np.mean([r["test_move_std_across_episodes"] for r in g]))})
    base = rows[0]
    for r in rows:
        r["delta_db2"] = r["mean_db2"] - base["mean_db2"]
        stds = [s for s in (r["std_db2"], base["std_db2"]) if s is not None]
        pooled = float(np.sqrt(np.mean(np.square(stds)))) if len(stds) == 2 else None
        r["exceeds_2_std"] = None if pooled is None or r is base else abs(r["delta_db2"]) > 2 * pooled
    return rows


def render_leave_one_out(out: dict, planner: str, episodes: int) -> str:
    """The Markdown report of `out` (planner_recipe's file: setting, test episodes, heuristics, runs)."""
    rows = leave_one_out_rows(out["runs"], planner, episodes)
    h = out.get("heuristics", {})
    yes_no = {True: "yes", False: "no", None: "–"}
    cols = {"run": lambda r: r["label"], "seeds": lambda r: str(r["seeds"]),
            "test cum. MSE (dB²)": lambda r: num(r["mean_db2"]) + (f" ± {r['std_db2']:.2f}" if r["std_db2"] is not None else ""),
            "Δ vs recipe (dB²)": lambda r: "–" if r["variant"] == "recipe" else f"{r['delta_db2']:+.2f}",
            "|Δ| > 2 std": lambda r: yes_no[r["exceeds_2_std"]],
            "saturated": lambda r: num(r["saturated_share"], ".1%"), "move std (cells)": lambda r: num(r["move_std_cells"])}
    lines = [f"# What each change of the trainer buys: {planner}, {episodes} training episodes, `{out['reward']}` reward", "",
             f"Generated by `python -m studies.planner_recipe.planner_recipe --reward {out['reward']} --planners {planner} "
             f"--episodes {episodes} "
             "--seeds S --without ...` (profile `" + str(out.get("profile")) + "`, main setting "
             f"{out.get('setting')}), scored on the first {out.get('test_episodes')} test episodes. Each row undoes one "
             "change of the recipe (`planner_training`, docs/parameters.md) and keeps the others; Δ > 0 means the "
             "run without the change is worse, so the change helps. |Δ| > 2 std compares Δ with twice the pooled "
             "std over seeds of the two rows. 'saturated': the share of actions with |a| > 0.99 over the last "
             "iterations; 'move std': the std of the executed moves across test episodes, a mean over slots and "
             "UAVs (0: the same moves in every episode).", "",
             *md_table(rows, cols), "",
             "On the same episodes (dB²): " + ", ".join(f"{name} {num(h.get(k))}" for k, name in (
                 ("random", "Random"), ("static", "Static UAVs"), ("open_loop", "the open loop"),
                 ("oracle", "the one-step oracle")) if k in h) + "."]
    return "\n".join(lines) + "\n"
