"""One display name and one colour per method, for every table, figure and sentence (issue 43 item 6).

    PLANNERS[slug]        "MADP", "Greedy", ...: the learned planners, the heuristics and the yardsticks
    RECONSTRUCTORS[slug]  "RecMAE", "RecMAE-TPS (ours)", "Kriging", ...
    COLOURS[slug]         the matplotlib colour of a planner, the same in every figure (colour_of(name): by its name)
    PAPER_MARK            how the paper's own numbers are drawn (colour, marker)

Slugs are the ones of `planner_runs`, the pool's jobs and the metrics files.
"""
from __future__ import annotations

PLANNERS = {"madp": "MADP", "cnn_attention": "MADDPG-CNN-Attention", "cnn": "MADDPG-CNN",
            "random": "Random", "lawnmower": "Lawnmower", "greedy": "Greedy", "static": "Static UAVs",
            "oracle": "One-step oracle (ground truth)", "present_oracle": "Present-field oracle (ground truth)",
            "open_loop": "Open loop (best fixed moves, training split)",
            "floor": "Placement floor (ground truth)"}
RECONSTRUCTORS = {"recmae": "RecMAE", "recmae_tps": "RecMAE-TPS (ours)", "ae": "AE", "kriging": "Kriging",
                  "tps": "TPS", "idw": "IDW", "nearest": "Nearest", "genie": "Genie (reference)",
                  "recmae_stage1": "RecMAE (Table II model)", "recmae_tuned": "RecMAE (planning fine-tuned)"}
COLOURS = {"madp": "C0", "cnn_attention": "C1", "cnn": "C2", "random": "C3", "greedy": "C4", "static": "C5",
           "lawnmower": "C6", "oracle": "0.35", "present_oracle": "0.6", "open_loop": "C9", "floor": "k"}
PAPER_MARK = ("C8", "x")  # olive crosses: no planner's colour


def colour_of(name: str, default: str | None = None) -> str | None:
    """The colour of a planner's display name (a learned row's "MADP (trained on stage1)" included), else default."""
    return COLOURS.get(planner_slug(name), default)


def planner_slug(name: str) -> str | None:
    """The slug of a display name (a learned row's "MADP (trained on stage1)" included), or None."""
    base = name.split(" (trained")[0]
    return next((s for s, n in PLANNERS.items() if n == base), None)
