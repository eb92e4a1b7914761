"""The simulated world's sections: run, grid, channel, mobility, dataset."""
from typing import ClassVar

from laeutils.core.settings.fields import (
    DEVICES,
    Section,
    at_least,
    nonneg,
    one_of,
    ordered,
    positive,
    probability,
    section,
    setting,
)


@section
class Run(Section):
    """Where and with how many threads the notebooks compute."""

    name: ClassVar[str] = 'run'

    threads: int = setting(
        positive, 'an integer >= 1',
        '–', 'ours',
        'CPU threads for numpy (BLAS, FFT workers) and torch, set in every notebook; the environment variable '
        '`LAE_THREADS` overrides it without rerunning any stage (parallel workers: `LAE_THREADS=1 dvc queue start -j '
        '2`)')
    device: str = setting(
        one_of(DEVICES), f"one of {list(DEVICES)} (auto: cuda when torch sees a GPU)",
        '–', 'ours',
        'where the learned reconstructors (RecMAE, RecMAE-TPS, AE) train and infer: `auto` (a GPU when torch sees '
        'one, else the CPU), `cpu` or `cuda` (an error without a GPU). Data, masks and random draws stay on the CPU, '
        "so the masks are the same on any device; the planners' small networks stay on the CPU. The environment "
        'variable `LAE_DEVICE` overrides it without rerunning any stage. The cpu profile pins `cpu`: its committed '
        'numbers are CPU runs. Not yet run on a GPU by us (no GPU was lent)')

@section
class Grid(Section):
    """The simulated area: a square of grid.area_m with cells of grid.cell_m."""

    name: ClassVar[str] = 'grid'

    area_m: float = setting(positive, 'a positive length in m', 'm', 'paper', 'side of the square area X')
    cell_m: float = setting(
        positive, 'a positive length in m that divides area_m',
        'm', 'paper',
        'Δx = Δy; H = W = area_m / cell_m = 64 cells')

@section
class Channel(Section):
    """The UE-to-sensor channel: log-distance path loss with a LoS probability and shadowing."""

    name: ClassVar[str] = 'channel'
    title: ClassVar[str] = '(Section III-B)'

    h_sensor_m: float = setting(positive, 'a positive height in m', 'm', 'paper', 'sensor altitude h_sensor')
    frequency_hz: float = setting(positive, 'a positive frequency in Hz', 'Hz', 'paper', 'carrier f; λ = c/f')
    d0_m: float = setting(
        positive, 'a positive reference distance in m',
        'm', 'ours',
        'reference distance of PL_d0 = 20 log10(4π d0/λ) (a loss, +37.55 dB)')
    n_los: float = setting(positive, 'a positive path-loss exponent', '–', 'paper', 'path-loss exponent n_LOS')
    n_nlos: float = setting(positive, 'a positive path-loss exponent', '–', 'paper', 'path-loss exponent n_NLOS')
    a_los: float = setting(
        positive, 'a positive number',
        '–', 'paper',
        'a of P_LOS = 1/(1 + a exp(−b(θ − a))), θ the elevation angle in degrees')
    b_los: float = setting(
        positive, 'a positive number (per degree)',
        '1/deg', 'paper',
        'b of P_LOS = 1/(1 + a exp(−b(θ − a)))')
    ue_tx_power_dbm: float = setting(None, 'a power in dBm', 'dBm', 'paper', 'P_UE')
    sigma_nlos_db: float = setting(
        nonneg, 'a standard deviation in dB, >= 0',
        'dB', 'paper',
        'shadowing standard deviation σ_NLOS')
    d_corr_m: float = setting(
        positive, 'a positive decorrelation distance in m',
        'm', 'paper',
        "Gudmundson decorrelation distance (space, and along each UE's track)")

@section
class Mobility(Section):
    """The pedestrians (UEs) on the two crossing roads."""

    name: ClassVar[str] = 'mobility'

    n_ues: tuple[int, int] = setting(
        ordered(at_least(1)), '[N_min, N_max] with 1 <= N_min <= N_max',
        'UEs', 'paper',
        'N drawn uniformly per episode')
    speed_mps: tuple[float, float] = setting(
        ordered(positive), '[v_min, v_max] in m/s with 0 < v_min <= v_max',
        'm/s', 'paper',
        'walking speed, drawn once per pedestrian')
    road_width_m: float = setting(
        positive, 'a positive width in m, smaller than area_m',
        'm', 'ours',
        'width of each of the two crossing roads')
    turn_prob: float = setting(
        probability, 'a probability in [0, 1]',
        '–', 'ours',
        'probability of turning at the intersection, per approach')
    frame_interval_s: float = setting(positive, 'a positive duration in s', 's', 'ours', 'time between frames')

@section
class Dataset(Section):
    """The episodes: n_T slots of T_i frames each, drawn per split from per-episode seeds."""

    name: ClassVar[str] = 'dataset'

    seed: int = setting(
        nonneg, 'an integer >= 0',
        '–', 'ours',
        'base of the per-episode seeds SeedSequence(seed, spawn_key=(split, episode))')
    train_episodes: int = setting(
        positive, 'an integer >= 1',
        'episodes', 'paper (1000 samples)',
        'training episodes; samples = episodes × slots')
    test_episodes: int = setting(positive, 'an integer >= 1', 'episodes', 'paper (200 samples)', 'test episodes')
    slots_per_episode: int = setting(positive, 'an integer >= 1 (n_T)', 'slots', 'paper', 'n_T')
    frames_per_slot: int = setting(positive, 'an integer >= 1 (T_i)', 'frames', 'paper', 'T_i')
