"""Kriging (batched = pykrige), the classical interpolators, and the API for every baseline."""
import numpy as np
import pytest

from laeutils.reconstruction.api import cell_centres_xy
from laeutils.reconstruction.interpolators import IDWReconstructor, NearestReconstructor, TPSReconstructor
from laeutils.reconstruction.kriging import (
    KrigingReconstructor,
    PyKrigeReconstructor,
    empirical_semivariogram,
    exponential_variogram,
    fit_exponential_variogram,
    krige_slot,
)
from laeutils.reconstruction.masks import random_sensor_masks


def smooth_slots(n=3, t=4, size=16, seed=0):
    """Smooth random fields (sums of a few Gaussian bumps) in dBm-like units: [n, t, size, size]."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:size, 0:size]
    out = np.zeros((n, t, size, size))
    for b in range(n):
        for _ in range(3):
            cx, cy, s = rng.uniform(0, size, 2).tolist() + [rng.uniform(2, 5)]
            drift = rng.normal(0, 0.3, 2)
            for k in range(t):
                out[b, k] += 15 * np.exp(-((xx - cx - k * drift[0]) ** 2 + (yy - cy - k * drift[1]) ** 2) / (2 * s * s))
    return (out - 80).astype(np.float32)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_kriging_equals_pykrige(seed):
    truth = smooth_slots(2, 3, 16, seed)
    mask = random_sensor_masks(np.random.default_rng(seed), 2, (16, 16), 0.12)
    ref, fast = PyKrigeReconstructor(4.0), KrigingReconstructor(4.0)
    grid = cell_centres_xy((16, 16), 4.0)
    for s in range(2):
        idx = np.flatnonzero(mask[s].ravel())
        z = truth[s].reshape(3, -1)[:, idx].astype(np.float64)
        a = fast._solve(grid[idx], z, grid)
        b = ref._solve(grid[idx], z, grid)
        assert np.abs(a - b).max() < 1e-6  # dB


def test_kriging_by_hand_two_points():
    # two sensors, no nugget: halfway between them the weights are 1/2 each by symmetry
    xy = np.array([[0.0, 0.0], [10.0, 0.0]])
    z = np.array([[-60.0, -80.0]])
    out = krige_slot(xy, z, np.array([[5.0, 0.0], [0.0, 0.0], [10.0, 0.0]]), [1.0, 30.0, 0.0])
    np.testing.assert_allclose(out, [[-70.0, -60.0, -80.0]], atol=1e-9)


def test_variogram_fit_recovers_known_parameters():
    # pairs drawn from an exact exponential model: the fit recovers psill and range
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 256, (300, 2))
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    cov = 36 * np.exp(-3 * d / 150) + 1e-8 * np.eye(300)
    z = np.linalg.cholesky(cov) @ rng.standard_normal((300, 64))  # 64 frames, independent
    vp = fit_exponential_variogram(xy, z.T, 512)
    assert vp[0] + vp[2] == pytest.approx(36, rel=0.15)
    assert vp[1] == pytest.approx(150, rel=0.3)
    lags, g, c = empirical_semivariogram(xy, z.T)
    assert (np.diff(lags) > 0).all() and (c > 0).all()
    assert exponential_variogram([2.0, 30.0, 0.5], 0.0) == pytest.approx(0.5)


ALL = [KrigingReconstructor(4.0), NearestReconstructor(4.0), IDWReconstructor(4.0), TPSReconstructor(4.0)]


@pytest.mark.parametrize("rec", ALL, ids=lambda r: r.name)
def test_exact_at_sensed_cells_and_finite(rec):
    truth = smooth_slots()
    mask = random_sensor_masks(np.random.default_rng(4), 3, (16, 16), 0.1)
    out = rec.reconstruct(np.where(mask[:, None], truth, np.nan), mask)
    assert out.shape == truth.shape and np.isfinite(out).all()
    m = np.broadcast_to(mask[:, None], truth.shape)
    np.testing.assert_allclose(out[m], truth[m], atol=1e-3)


@pytest.mark.parametrize("rec", [KrigingReconstructor(4.0), TPSReconstructor(4.0), IDWReconstructor(4.0)], ids=lambda r: r.name)
def test_interpolators_beat_the_sensed_mean_on_smooth_fields(rec):
    truth = smooth_slots(seed=3)
    mask = random_sensor_masks(np.random.default_rng(5), 3, (16, 16), 0.15)
    out = rec.reconstruct(np.where(mask[:, None], truth, np.nan), mask)
    mean = np.nanmean(np.where(mask[:, None], truth, np.nan), axis=(2, 3), keepdims=True)
    assert ((out - truth) ** 2).mean() < 0.5 * ((mean - truth) ** 2).mean()


def test_time_varying_masks_are_handled_per_frame():
    truth = smooth_slots(1, 2)
    mask = np.stack([random_sensor_masks(np.random.default_rng(k), 1, (16, 16), 0.1)[0] for k in range(2)])[None]
    out = TPSReconstructor(4.0).reconstruct(np.where(mask, truth, np.nan), mask)
    np.testing.assert_allclose(out[mask], truth[mask], atol=1e-3)


@pytest.mark.parametrize("rec", ALL, ids=lambda r: r.name)
def test_bad_input(rec):
    with pytest.raises(ValueError, match="empty"):
        rec.reconstruct(smooth_slots(1, 2), np.zeros((1, 16, 16), bool))
    with pytest.raises(ValueError, match="bool"):
        rec.reconstruct(smooth_slots(1, 2), np.ones((1, 16, 16), np.int8))


def test_genie_is_exact_without_shadowing_and_never_reads_unsensed_truth(params):
    import dataclasses

    from laeutils.reconstruction.kriging import GenieKriging
    from laeutils.world.channel import ChannelModel

    ch = dataclasses.replace(ChannelModel.from_params(params), area_m=64.0)  # 16 x 16 cells of 4 m
    rng = np.random.default_rng(0)
    ue_xy = rng.uniform(0, 64, (2, 3, 2, 2))  # [slots, T, N, 2]
    truth = ch.power_map_dbm(ue_xy)  # no shadowing: the mean map is the whole map
    mask = random_sensor_masks(rng, 2, (16, 16), 0.1)
    out = GenieKriging(ch, ue_xy, 4.0).reconstruct(np.where(mask[:, None], truth, np.nan), mask)
    np.testing.assert_allclose(out, truth, atol=1e-3)
    with pytest.raises(ValueError, match="bound to 2 slots"):
        GenieKriging(ch, ue_xy, 4.0).reconstruct(truth[:1], mask[:1])
