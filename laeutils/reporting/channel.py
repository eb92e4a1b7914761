"""Notebook 01's figures: the channel model of Section III-B drawn from its own functions (laeutils.world)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from laeutils.reporting import plots
from laeutils.world import channel as C


def fig_los_and_path_loss(ch: dict, pl_d0_db: float):
    """(a) P_LOS against the elevation angle θ (deg, Eq. Los); (b) the path loss (dB) against the ground distance
    (m) to a sensor ch["h_sensor_m"] up: LOS, NLOS (mean, no shadowing) and their P_LOS-weighted sum (Eq. LOSNLOS).
    `ch`: the channel section; `pl_d0_db`: PL at d0 (C.reference_path_loss_db)."""
    theta = np.linspace(0, 90, 181)
    d2d = np.linspace(0, 360, 361)
    d3d = np.hypot(d2d, ch["h_sensor_m"])
    p_los = C.los_probability(C.elevation_deg(d2d, ch["h_sensor_m"]), ch["a_los"], ch["b_los"])
    pl_los = C.path_loss_db(d3d, pl_d0_db, ch["n_los"], ch["d0_m"])
    pl_nlos = C.path_loss_db(d3d, pl_d0_db, ch["n_nlos"], ch["d0_m"])

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2), constrained_layout=True)
    a1.plot(theta, C.los_probability(theta, ch["a_los"], ch["b_los"]))
    a1.set(xlabel="elevation angle from the UE to the sensor (deg)", ylabel="probability of line of sight",
           title="Line-of-sight probability")
    a2.plot(d2d, pl_los, label="line of sight")
    a2.plot(d2d, pl_nlos, label="no line of sight (mean)")
    a2.plot(d2d, p_los * pl_los + (1 - p_los) * pl_nlos, "k", label="expected (weighted by the LOS probability)")
    a2.set(xlabel="ground distance from the UE (m)", ylabel="path loss (dB)",
           title=f"Path loss to a sensor {ch['h_sensor_m']:.0f} m up")
    a2.legend(fontsize=8)
    return fig


def fig_shadowing(samples: np.ndarray, lags: np.ndarray, measured: np.ndarray, ch: dict, grid: dict):
    """(a) one shadowing field samples[0] (dB, [H, W]); (b) the correlation measured on `samples` ([N, H, W]) at
    `lags` (cells) beside the Gudmundson model exp(−d / d_corr) (d in m)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    plots.power_map(a1, samples[0], grid["area_m"], title=f"One shadowing field (std {ch['sigma_nlos_db']:g} dB)",
                    cmap="RdBu_r", label="shadowing (dB)")
    a2.plot(lags * grid["cell_m"], measured, "o", ms=3, label=f"measured on {len(samples)} sampled fields")
    a2.plot(lags * grid["cell_m"], np.exp(-lags * grid["cell_m"] / ch["d_corr_m"]), "k",
            label=f"model: exp(−d / {ch['d_corr_m']:g} m)")
    a2.set(xlabel="distance between two cells (m)", ylabel="correlation of the shadowing",
           title=f"Spatial correlation (sample std {samples.std():.2f} dB)")
    a2.legend(fontsize=8)
    return fig
