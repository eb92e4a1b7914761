"""The planning reward's reconstructor, chosen by `planning.reward_reconstructor`, and the environment factory.

    stage1   the Table II RecMAE (data/recmae/checkpoint.pt): the paper's protocol, "the reconstruction
             error as computed by the GenAI reconstructor"
    tuned    RecMAE fine-tuned on planning-like masks (data/planning_rec/checkpoint.pt, notebook 05)
    tps      thin-plate spline (no training)
    kriging  ordinary kriging (no training; slow)
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from laeutils.core.device import device_for
from laeutils.core.params import REWARD_RECONSTRUCTORS
from laeutils.core.paths import input_dir
from laeutils.planning.env import CartographyVecEnv
from laeutils.reconstruction.api import Reconstructor
from laeutils.reconstruction.interpolators import TPSReconstructor
from laeutils.reconstruction.kriging import KrigingReconstructor
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor

CHECKPOINTS = {"stage1": "recmae", "tuned": "planning_rec"}  # the data/ folders holding their checkpoint.pt


def reward_reconstructor(params: dict, kind: str, data_dir: str | Path,
                         batch_size: int | None = None) -> tuple[Reconstructor, tuple[float, float] | None]:
    """(reconstructor, its training normalisation (mean dBm, std dB) or None for the classical ones).
    The checkpoint is `data_dir/<folder>/checkpoint.pt`, or the pipeline's when data_dir lacks it (a run by hand).
    A learned one runs on the device of `params` (`device.device_for`: LAE_DEVICE, else run.device)."""
    if kind not in REWARD_RECONSTRUCTORS:
        raise ValueError(f"reward reconstructor {kind!r} is not one of {list(REWARD_RECONSTRUCTORS)}")
    if kind in CHECKPOINTS:
        rec = RecMAEReconstructor.from_checkpoint(input_dir(Path(data_dir), CHECKPOINTS[kind]) / "checkpoint.pt",
                                                  r_patch=params["planning"]["reward_r_patch"],
                                                  patch_draws=params["planning"]["reward_patch_draws"],
                                                  batch_size=batch_size or params["evaluation"]["batch_size"],
                                                  device=device_for(params))
        rec.name = f"RecMAE ({kind})"
        return rec, (rec.norm.mean_dbm, rec.norm.std_db)
    cls = {"tps": TPSReconstructor, "kriging": KrigingReconstructor}[kind]
    return cls.from_params(params), None


def make_env(params: dict, maps: np.ndarray, kind: str, data_dir: str | Path,
             batch_size: int | None = None) -> CartographyVecEnv:
    """The `planning` section's environment on maps [E, n_T, T, H, W] dBm with the `kind` reward reconstructor.

    Observations are normalised with the reconstructor's training constants, or, for the classical
    reconstructors, with the mean and std of `maps` (stated here because it is a choice)."""
    rec, norm = reward_reconstructor(params, kind, data_dir, batch_size)
    if norm is None:
        norm = (float(np.mean(maps)), float(np.std(maps)))
    return CartographyVecEnv.from_params(params, maps, rec, norm)
