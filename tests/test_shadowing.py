"""Gudmundson shadowing: marginal statistics and spatial/temporal correlation.

Tolerances: the fields are strongly correlated (d_corr = 12.5 cells), so estimates are made
over 1500 fields and compared within 4 standard errors measured from the sample itself, or
within 0.03 in correlation (about 4 standard errors for these sizes).
"""
import numpy as np
import pytest

from laeutils.world.shadowing import GudmundsonField

SIGMA, CELL, DCORR = 6.0, 4.0, 50.0


@pytest.fixture(scope="module")
def fields():
    f = GudmundsonField((64, 64), CELL, SIGMA, DCORR)
    return f, f.sample(np.random.default_rng(123), 1500).astype(np.float64)


def test_mean_and_std(fields):
    _, x = fields
    per_field_mean = x.mean(axis=(1, 2))
    stderr = per_field_mean.std() / np.sqrt(len(x))
    assert abs(x.mean()) < 4 * stderr
    assert x.std() == pytest.approx(SIGMA, rel=0.03)


@pytest.mark.parametrize("lag_cells", [1, 2, 5, 10, 20])
def test_spatial_correlation_matches_exponential(fields, lag_cells):
    _, x = fields
    expected = np.exp(-lag_cells * CELL / DCORR)
    along_x = (x[:, :, :-lag_cells] * x[:, :, lag_cells:]).mean() / SIGMA**2
    along_y = (x[:, :-lag_cells, :] * x[:, lag_cells:, :]).mean() / SIGMA**2
    assert along_x == pytest.approx(expected, abs=0.03)
    assert along_y == pytest.approx(expected, abs=0.03)


def test_diagonal_lag_uses_euclidean_distance(fields):
    _, x = fields
    # lag (3, 4) cells = 5 cells = 20 m
    c = (x[:, :-3, :-4] * x[:, 3:, 4:]).mean() / SIGMA**2
    assert c == pytest.approx(np.exp(-20 / DCORR), abs=0.03)


def test_embedding_is_exact_on_the_paper_grid(fields):
    f, _ = fields
    assert f.pad == (128, 128)  # 2x padding already gives a non-negative spectrum


def test_temporal_update_keeps_variance_and_correlation():
    f = GudmundsonField((64, 64), CELL, SIGMA, DCORR)
    rng = np.random.default_rng(7)
    x0 = f.sample(rng, 600).astype(np.float64)
    x = x0.copy()
    for _ in range(20):  # 20 steps of 1.25 m: total displacement 25 m
        x = f.evolve(x, np.full(len(x), 1.25), rng).astype(np.float64)
    assert x.std() == pytest.approx(SIGMA, rel=0.03)
    # correlation after 20 AR(1) steps is exp(-25/50) = 0.6065
    corr = (x0 * x).mean() / SIGMA**2
    assert corr == pytest.approx(np.exp(-25 / DCORR), abs=0.03)


def test_no_move_keeps_the_field_and_walk_shapes():
    f = GudmundsonField((16, 16), CELL, SIGMA, DCORR)
    rng = np.random.default_rng(1)
    x = f.sample(rng, 3)
    np.testing.assert_array_equal(f.evolve(x, np.zeros(3), rng), x)
    walk = f.walk(rng, np.ones((9, 2)))
    assert walk.shape == (10, 2, 16, 16) and walk.dtype == np.float32
