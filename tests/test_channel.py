"""Channel formulas against values worked out by hand (f = 1.8 GHz, h = 50 m, Table I)."""
import math

import numpy as np
import pytest

from laeutils.world import channel as C


def test_elevation_angle_by_hand():
    # arctan(50/50) = 45 deg; right above the UE (d2D = 0) the angle is 90 deg
    assert C.elevation_deg(50.0, 50.0) == pytest.approx(45.0)
    assert C.elevation_deg(0.0, 50.0) == pytest.approx(90.0)
    # arctan(50/100) = 26.5651 deg
    assert C.elevation_deg(100.0, 50.0) == pytest.approx(26.56505, abs=1e-5)


def test_los_probability_by_hand():
    # at theta = a the exponent vanishes: 1 / (1 + 9.61) = 0.0942507
    assert C.los_probability(9.61, 9.61, 0.16) == pytest.approx(1 / 10.61)
    # theta = 45: 9.61 * exp(-0.16 * 35.39) = 0.0333784 -> 0.9676919
    assert C.los_probability(45.0, 9.61, 0.16) == pytest.approx(0.9676919, abs=1e-7)
    # monotone increasing in the elevation angle, and a probability
    th = np.linspace(0, 90, 91)
    p = C.los_probability(th, 9.61, 0.16)
    assert np.all(np.diff(p) > 0) and p.min() > 0 and p.max() < 1


def test_reference_path_loss_is_a_positive_loss():
    # lambda = c / f = 0.1665514 m; 20 log10(4 pi / lambda) = 20 log10(75.45042) = 37.55323 dB
    assert C.reference_path_loss_db(1.8e9, 1.0) == pytest.approx(37.55323, abs=1e-5)
    # doubling the frequency adds 20 log10(2) = 6.0206 dB
    assert C.reference_path_loss_db(3.6e9) - C.reference_path_loss_db(1.8e9) == pytest.approx(6.0206, abs=1e-4)


def test_path_loss_by_hand():
    # PL_LOS(50 m) = 37.55323 + 22 log10(50) = 37.55323 + 37.37734 = 74.93057 dB
    assert C.path_loss_db(50.0, 37.5532333, 2.2) == pytest.approx(74.93057, abs=1e-4)
    # PL_NLOS(50 m) without shadowing = 37.55323 + 38 log10(50) = 102.11409 dB
    assert C.path_loss_db(50.0, 37.5532333, 3.8) == pytest.approx(102.11409, abs=1e-4)


def test_received_power_by_hand(params):
    ch = C.ChannelModel.from_params(params)
    # UE at the centre of cell (row 0, col 0) = (2 m, 2 m): that cell sees d2D = 0, d3D = 50 m,
    # P_LOS = 0.9999751, so P = 20 - (0.9999751*74.93057 + 0.0000249*102.11409) = -54.93125 dBm
    pmap = ch.power_map_dbm(np.array([[2.0, 2.0]]))
    assert pmap.shape == (64, 64)
    assert pmap[0, 0] == pytest.approx(-54.93125, abs=1e-3)
    # a UE at (0 m, 2 m) is d2D = 50 m (theta = 45 deg) from the cell centred at (50 m, 2 m):
    # d3D = 70.71068 m, PL_LOS = 78.24190, PL_NLOS = 107.83366,
    # 20 - (0.9676919*78.24190 + 0.0323081*107.83366) = -59.19796 dBm
    pmap = ch.power_map_dbm(np.array([[0.0, 2.0]]))
    assert pmap[0, 12] == pytest.approx(-59.19796, abs=1e-3)
    # two co-located UEs add in mW: +10 log10(2) = +3.0103 dB
    pmap2 = ch.power_map_dbm(np.array([[0.0, 2.0], [0.0, 2.0]]))
    assert pmap2[0, 12] == pytest.approx(-59.19796 + 3.0103, abs=1e-3)


def test_absent_ues_are_ignored_and_shadowing_enters_weighted_by_p_nlos(params):
    ch = C.ChannelModel.from_params(params)
    one = ch.power_map_dbm(np.array([[100.0, 130.0]]))
    padded = ch.power_map_dbm(np.array([[100.0, 130.0], [np.nan, np.nan]]))
    np.testing.assert_allclose(one, padded, atol=1e-5)
    # a +10 dB shadowing term lowers the power by P_NLOS * 10 dB
    _, p_nlos = ch.link_terms(np.array([[100.0, 130.0]]))
    shadowed = ch.power_map_dbm(np.array([[100.0, 130.0]]), np.full((1, 64, 64), 10.0))
    np.testing.assert_allclose(one - shadowed, 10.0 * p_nlos[0], atol=1e-4)
    with pytest.raises(ValueError, match="at least one UE"):
        ch.power_map_dbm(np.array([[np.nan, np.nan]]))


def test_dbm_mw_round_trip():
    p = np.array([-100.0, -54.9, 0.0, 20.0])
    np.testing.assert_allclose(C.mw_to_dbm(C.dbm_to_mw(p)), p)
    assert C.dbm_to_mw(20.0) == pytest.approx(100.0)
    assert math.isclose(C.cell_centres_m(256, 4)[-1], 254.0)


def test_strongest_power_bounds_the_dataset_by_hand(params):
    ch = C.ChannelModel.from_params(params)
    # P_UE − PL_LOS(50 m) = 20 − 74.93057 = −54.93057 dBm for one UE; five co-located UEs add 10 log10(5) = 6.98970 dB
    assert ch.strongest_power_dbm(1) == pytest.approx(-54.93057, abs=1e-4)
    assert ch.strongest_power_dbm(5) == pytest.approx(-54.93057 + 6.98970, abs=1e-4)
    xy = np.array([[2.0, 2.0]] * 5)  # five UEs at one cell centre: the strongest map there is
    assert ch.power_map_dbm(xy).max() <= ch.strongest_power_dbm(5) + 1e-3
