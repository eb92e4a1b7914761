"""What notebook 06 evaluates, named once: the notebook and the pool's jobs (`laeutils.planning.jobs`) read it.

    PLANNING_REWARDS     the reward reconstructors the heuristics are evaluated under
    YARDSTICK_REWARDS    ... and the one-step oracle, the open-loop yardstick and the placement floor
    planning_starts      the starts: the `planning` start first, the centre beside it
"""
from __future__ import annotations

PLANNING_REWARDS = ("stage1", "tuned", "tps")
YARDSTICK_REWARDS = ("stage1", "tuned")


def planning_starts(params: dict) -> dict:
    """{start name: formation}: the `planning` start ("configured" for a list of cells), and the centre when
    that is not it."""
    pl = params["planning"]
    main = pl["init_positions"] if isinstance(pl["init_positions"], str) else "configured"
    return {main: pl["init_positions"], **({"centre": "centre"} if main != "centre" else {})}
