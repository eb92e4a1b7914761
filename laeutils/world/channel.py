"""Channel model of Section III-B: probabilistic LOS/NLOS path loss seen from sensors at h_sensor.

Units: distances in m, angles in degrees, losses in dB, powers in dBm (mW when linear).
Shadowing fields come from `laeutils.world.shadowing`; this module only combines them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

C_LIGHT = 299_792_458.0  # m/s


def elevation_deg(d2d_m, h_m):
    """θ = arctan(h_sensor / d_2D) in degrees (θ = 90° right above the UE)."""
    return np.degrees(np.arctan2(h_m, d2d_m))


def los_probability(theta_deg, a_los: float, b_los: float):
    """Eq. (Los): P_LOS = 1 / (1 + a·exp(−b(θ − a))), θ in degrees (Al-Hourani urban fit)."""
    return 1.0 / (1.0 + a_los * np.exp(-b_los * (theta_deg - a_los)))


def reference_path_loss_db(frequency_hz: float, d0_m: float = 1.0) -> float:
    """Free-space loss at d0, PL_d0 = 20·log10(4π d0 / λ) dB, λ = c/f.

    The paper writes 20·log10(λ / (4π d0)), which is the same magnitude with the sign of a
    gain (−37.55 dB at 1.8 GHz, d0 = 1 m); we use it as a positive loss (+37.55 dB).
    """
    lam = C_LIGHT / frequency_hz
    return float(20.0 * np.log10(4.0 * np.pi * d0_m / lam))


def path_loss_db(d3d_m, pl_d0_db: float, exponent: float, d0_m: float = 1.0):
    """PL = PL_d0 + 10·n·log10(d_3D / d0) in dB (Section III-B, without the shadowing term)."""
    return pl_d0_db + 10.0 * exponent * np.log10(d3d_m / d0_m)


def dbm_to_mw(p_dbm):
    return np.power(10.0, np.asarray(p_dbm) / 10.0)


def mw_to_dbm(p_mw):
    """Eq. (generateDBM): P_dBm = 10·log10(P_mW)."""
    return 10.0 * np.log10(p_mw)


def cell_centres_m(area_m: float, cell_m: float) -> np.ndarray:
    """Centres of the grid cells along one axis, in m (2, 6, ..., 254 for 256 m / 4 m)."""
    n = int(round(area_m / cell_m))
    return (np.arange(n) + 0.5) * cell_m


@dataclass(frozen=True)
class ChannelModel:
    """The paper's channel on an H×W grid of sensor positions at height h_sensor_m.

    No defaults: build it with `from_params` (or pass every value), so it never disagrees with the profile."""

    area_m: float
    cell_m: float
    h_sensor_m: float
    frequency_hz: float
    d0_m: float
    n_los: float
    n_nlos: float
    a_los: float
    b_los: float
    ue_tx_power_dbm: float

    @classmethod
    def from_params(cls, params: dict) -> "ChannelModel":
        ch = params["channel"]
        keys = ("h_sensor_m", "frequency_hz", "d0_m", "n_los", "n_nlos", "a_los", "b_los", "ue_tx_power_dbm")
        return cls(area_m=params["grid"]["area_m"], cell_m=params["grid"]["cell_m"], **{k: ch[k] for k in keys})

    @property
    def shape(self) -> tuple[int, int]:
        n = int(round(self.area_m / self.cell_m))
        return n, n

    def strongest_power_dbm(self, n_ues: int) -> float:
        """An upper bound on any cell's received power (dBm): n_ues UEs right below the sensor, in LOS.

        P_UE − PL_LOS(d_3D = h_sensor) + 10·log10(n_ues); shadowing enters only the NLOS term, whose weight
        is ~1e-5 there, and NLOS is weaker than LOS at every distance up to a 4σ shadow on our channel."""
        pl = path_loss_db(self.h_sensor_m, reference_path_loss_db(self.frequency_hz, self.d0_m), self.n_los, self.d0_m)
        return float(self.ue_tx_power_dbm - pl + 10.0 * np.log10(n_ues))

    def link_terms(self, ue_xy: np.ndarray):
        """Mean received power per UE before shadowing, and the NLOS weight.

        ue_xy: [..., N, 2] UE positions in m (NaN rows = absent UEs). Returns (p_mean_dbm, p_nlos),
        each [..., N, H, W], with p_mean = P_UE − (P_LOS·PL_LOS + P_NLOS·PL_NLOS,mean) (Eq. LOSNLOS).
        """
        ue_xy = np.asarray(ue_xy, dtype=np.float32)  # float32 keeps a 160-frame episode fast; error ~1e-5 dB
        c = cell_centres_m(self.area_m, self.cell_m).astype(np.float32)
        dx = c[None, :] - ue_xy[..., 0, None, None]  # x varies along W (columns)
        dy = c[:, None] - ue_xy[..., 1, None, None]  # y varies along H (rows)
        d2d = np.hypot(dx, dy)
        d3d = np.hypot(d2d, self.h_sensor_m)
        p_los = los_probability(elevation_deg(d2d, self.h_sensor_m), self.a_los, self.b_los)
        pl_d0 = reference_path_loss_db(self.frequency_hz, self.d0_m)
        pl_los = path_loss_db(d3d, pl_d0, self.n_los, self.d0_m)
        pl_nlos = path_loss_db(d3d, pl_d0, self.n_nlos, self.d0_m)
        p_mean = self.ue_tx_power_dbm - (p_los * pl_los + (1.0 - p_los) * pl_nlos)
        return p_mean, 1.0 - p_los

    def power_map_dbm(self, ue_xy: np.ndarray, shadow_db: np.ndarray | None = None) -> np.ndarray:
        """Radio power map in dBm: Σ_i 10^(P_i/10) over the UEs, back to dBm (Eqs. LOSNLOS, generateDBM).

        ue_xy: [..., N, 2] in m, NaN for absent UEs; shadow_db: X_NLOS per UE, [..., N, H, W] in dB
        (enters PL_NLOS, so it is weighted by P_NLOS). Returns [..., H, W] float64 dBm.
        """
        p_mean, p_nlos = self.link_terms(ue_xy)
        p_ue = p_mean if shadow_db is None else p_mean - p_nlos * shadow_db
        present = ~np.isnan(ue_xy[..., 0])
        lin = np.where(present[..., None, None], dbm_to_mw(np.nan_to_num(p_ue, nan=-np.inf)), np.float32(0))
        total = lin.sum(axis=-3)
        if np.any(total <= 0):
            raise ValueError("power_map_dbm needs at least one UE per frame (all rows of ue_xy are NaN)")
        return mw_to_dbm(total)
