"""What notebook 06 evaluates, named once: the notebook and the pool's jobs (`laeutils.pipeline.jobs`) read it.

    planning_rewards(params)    the reward reconstructors the heuristics are evaluated under: `planning.rewards`
                                and tps (the thin-plate spline, seconds)
    yardstick_rewards(params)   ... and the one-step oracle, the open-loop yardstick and the placement floor (and
                                every planner, notebooks 07, 08, 10): `planning.rewards`
    planning_starts(params)     the starts: the `planning` start first, the centre beside it
"""
from __future__ import annotations


def yardstick_rewards(params: dict) -> list[str]:
    return list(params["planning"]["rewards"])


def planning_rewards(params: dict) -> list[str]:
    return list(dict.fromkeys([*params["planning"]["rewards"], "tps"]))


def planning_starts(params: dict) -> dict:
    """{start name: formation}: the `planning` start ("configured" for a list of cells), and the centre when
    that is not it."""
    pl = params["planning"]
    main = pl["init_positions"] if isinstance(pl["init_positions"], str) else "configured"
    return {main: pl["init_positions"], **({"centre": "centre"} if main != "centre" else {})}
