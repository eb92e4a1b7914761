import numpy as np
import pytest

from laeutils.world.mobility import Crossroad


@pytest.fixture
def road():
    return Crossroad(256.0, 12.0, (1.0, 1.5), turn_prob=0.5)


@pytest.mark.parametrize("seed", range(5))
def test_pedestrians_stay_on_roads_inside_the_area(road, seed):
    xy, _ = road.simulate(np.random.default_rng(seed), 5, 600, 1.0)  # long enough to reach the edges
    assert road.on_road(xy).all()
    assert xy.min() >= 0 and xy.max() <= 256


@pytest.mark.parametrize("seed", range(5))
def test_speeds_in_range_and_path_length_per_frame(road, seed):
    dt = 1.0
    xy, v = road.simulate(np.random.default_rng(seed), 5, 300, dt)
    assert np.all((v >= 1.0) & (v <= 1.5))
    step = np.linalg.norm(np.diff(xy, axis=0), axis=-1)
    # displacement never exceeds v*dt; it is shorter only in frames with a corner or a turn-back
    assert np.all(step <= v * dt + 1e-9)
    assert np.isclose(step, v * dt).mean() > 0.9


def test_turns_happen_and_are_seeded(road):
    a, _ = road.simulate(np.random.default_rng(3), 20, 400, 1.0)
    b, _ = road.simulate(np.random.default_rng(3), 20, 400, 1.0)
    np.testing.assert_array_equal(a, b)
    c = road.c
    on_h = np.abs(a[..., 1] - c) <= 6
    on_v = np.abs(a[..., 0] - c) <= 6
    only_h, only_v = on_h & ~on_v, on_v & ~on_h
    switched = (only_h[:-1, :, None] & only_v[1:, :, None]) | (only_v[:-1, :, None] & only_h[1:, :, None])
    ever = (only_h.any(0) & only_v.any(0))
    assert ever.sum() >= 3  # with turn_prob 0.5 some of 20 walkers change road within 400 s
    assert not switched.any()  # never jumps from one road arm to the other in one frame


def test_bad_road_width():
    with pytest.raises(ValueError, match="road_width_m"):
        Crossroad(256.0, 300.0, (1.0, 1.5), 0.3)
    with pytest.raises(ValueError, match="turn_prob"):
        Crossroad(256.0, 12.0, (1.0, 1.5), 1.5)
