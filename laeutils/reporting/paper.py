"""The paper's numbers (docs/paper_reported.yaml) under our names, and its measure of a gain."""
from __future__ import annotations

from pathlib import Path

import yaml


def load_reported(path: str | Path) -> dict:
    return yaml.safe_load(Path(path).read_text())


def reduction(ours: float, other: float) -> float:
    """The paper's 'reduction in reconstruction error': (other − ours) / other."""
    return (other - ours) / other


def paper_fig_ex2_1(reported: dict) -> dict:
    """The paper's Fig. ex2_1 cumulative MSE (dB²) by our planner names (docs/paper_reported.yaml)."""
    rep = reported["fig_ex2_1_cumulative_mse"]
    return {"MADP": rep["MADP"], "MADDPG-CNN-Attention": rep["CNN-Attention"], "MADDPG-CNN": rep["CNN"], "Random": rep["Random"]}


def paper_ablations(reported: dict) -> dict:
    """The paper's MADP values by our labels: {"spacing": {"4": ..., "none": ...}, "uavs": {"1": ...}}."""
    return {"spacing": {str(k): v for k, v in reported["fig_ex2_2_static_spacing"].items()},
            "uavs": {str(k): v for k, v in reported["fig_ex2_3_uav_count"].items()}}
