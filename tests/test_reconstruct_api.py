"""The shared reconstruction API: validation of inputs, for every reconstructor in the project."""
import dataclasses

import numpy as np
import pytest

from laeutils.core import params as P
from laeutils.reconstruction.api import Reconstructor, metrics, validate_inputs
from laeutils.reconstruction.masks import evaluation_masks, expand_time, n_sensed, random_sensor_masks


class MeanOfSensed(Reconstructor):
    """Reference reconstructor for the tests: every cell gets the mean sensed value of its frame."""

    name = "mean"

    def _reconstruct(self, observed, mask):
        mean = (observed * mask).sum((2, 3)) / mask.sum((2, 3))
        return np.broadcast_to(mean[..., None, None], observed.shape)


def reconstructors():
    from laeutils.reconstruction.ae import AEReconstructor, CompletionAE
    from laeutils.reconstruction.interpolators import IDWReconstructor, NearestReconstructor, TPSReconstructor
    from laeutils.reconstruction.kriging import GenieKriging, KrigingReconstructor
    from laeutils.reconstruction.learned import Normaliser
    from laeutils.reconstruction.recmae import RecMAE
    from laeutils.reconstruction.recmae_fit import RecMAEReconstructor
    from laeutils.world.channel import ChannelModel

    norm = Normaliser(-70.0, 10.0)
    model = RecMAE(frames=4, size=(16, 16), patch=(2, 4, 4), dim=16, encoder_layers=1, decoder_layers=1, heads=2,
                   mlp_ratio=2.0)
    ue_xy = np.full((2, 4, 1, 2), 30.0)  # one UE per slot at (30 m, 30 m)
    return [MeanOfSensed(), RecMAEReconstructor(model, norm, r_patch=0.5),
            AEReconstructor(CompletionAE(frames=4, width=4, latent=8), norm),
            KrigingReconstructor(4.0), TPSReconstructor(4.0), IDWReconstructor(4.0), NearestReconstructor(4.0),
            GenieKriging(dataclasses.replace(ChannelModel.from_params(P.resolve_profile("smoke")), area_m=64.0), ue_xy, 4.0)]


GOOD_OBS = np.full((2, 4, 16, 16), -70.0, np.float32)
GOOD_MASK = np.zeros((2, 16, 16), bool)
GOOD_MASK[:, 3, 5] = GOOD_MASK[:, 10, 2] = True


def _field():
    """A smooth, time-varying field (dBm) and a 10 % random mask: real inputs, not a constant."""
    rr, cc = np.mgrid[0:16, 0:16]
    t = np.arange(4)[:, None, None]
    f = -80 + 0.8 * rr + 0.5 * cc + 3 * np.sin((rr + t) / 3.0) * np.cos(cc / 4.0)
    obs = np.stack([f, f[:, ::-1]]).astype(np.float32)  # two different slots
    mask = random_sensor_masks(np.random.default_rng(5), 2, (16, 16), 0.10)
    return obs, mask


@pytest.mark.parametrize("rec", reconstructors(), ids=lambda r: r.name)
def test_good_input_gives_finite_maps_that_honour_the_readings(rec):
    obs, mask = _field()
    out = rec.reconstruct(np.where(mask[:, None], obs, np.nan), mask)
    assert out.shape == obs.shape and out.dtype == np.float32 and np.isfinite(out).all()
    out4 = rec.reconstruct(np.where(mask[:, None], obs, np.nan), expand_time(mask, 4).copy())
    np.testing.assert_allclose(out, out4)
    if rec.name not in ("mean", ) and not rec.name.startswith("Genie"):  # every method but these interpolates
        m = expand_time(mask, 4)
        np.testing.assert_allclose(out[m], obs[m], atol=2e-3)


def test_tps_reproduces_a_plane_and_classical_methods_beat_the_mean():
    from laeutils.reconstruction.interpolators import IDWReconstructor, NearestReconstructor, TPSReconstructor
    from laeutils.reconstruction.kriging import KrigingReconstructor

    rr, cc = np.mgrid[0:16, 0:16]
    plane = np.broadcast_to(-80 + 0.8 * rr + 0.5 * cc, (1, 3, 16, 16)).astype(np.float64)
    mask = random_sensor_masks(np.random.default_rng(2), 1, (16, 16), 0.10)
    out = TPSReconstructor(4.0).reconstruct(np.where(mask[:, None], plane, np.nan), mask, dtype=np.float64)
    np.testing.assert_allclose(out, plane, atol=1e-6)  # a degree-1 polynomial is in the TPS's span
    obs, mask = _field()
    base = ((MeanOfSensed().reconstruct(np.where(mask[:, None], obs, np.nan), mask) - obs) ** 2).mean()
    for rec in (KrigingReconstructor(4.0), TPSReconstructor(4.0), IDWReconstructor(4.0), NearestReconstructor(4.0)):
        err = ((rec.reconstruct(np.where(mask[:, None], obs, np.nan), mask) - obs) ** 2).mean()
        assert err < 0.5 * base, (rec.name, err, base)


@pytest.mark.parametrize("rec", reconstructors(), ids=lambda r: r.name)
@pytest.mark.parametrize("obs,mask,words", [
    (GOOD_OBS[0], GOOD_MASK, r"\[B, T, H, W\]"),                            # wrong rank
    (GOOD_OBS, GOOD_MASK[:, :8], "mask must be"),                            # wrong mask shape
    (GOOD_OBS, GOOD_MASK.astype(np.uint8), "bool"),                          # wrong mask dtype
    (GOOD_OBS, np.zeros_like(GOOD_MASK), "empty"),                           # empty mask
    (GOOD_OBS.astype(np.int32), GOOD_MASK, "float"),                         # not dBm floats
])
def test_bad_input_raises_value_error(rec, obs, mask, words):
    with pytest.raises(ValueError, match=words):
        rec.reconstruct(obs, mask)


@pytest.mark.parametrize("rec", reconstructors(), ids=lambda r: r.name)
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nan_or_inf_at_sensed_cells_is_rejected_but_allowed_elsewhere(rec, bad):
    obs = GOOD_OBS.copy()
    obs[0, 1, 3, 5] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        rec.reconstruct(obs, GOOD_MASK)
    obs = GOOD_OBS.copy()
    obs[0, 1, 0, 0] = bad  # an unsensed cell: never read
    assert np.isfinite(rec.reconstruct(obs, GOOD_MASK)).all()


def test_masks_have_exact_counts_and_are_shared():
    m = random_sensor_masks(np.random.default_rng(0), 5, (64, 64), 0.03)
    assert (m.sum((1, 2)) == 123).all()  # round(0.03 * 4096) = 122.88 -> 123
    assert n_sensed(0.10, (64, 64)) == 410 and n_sensed(0.05, (64, 64)) == 205
    np.testing.assert_array_equal(evaluation_masks(4, (64, 64), 0.05, 1), evaluation_masks(4, (64, 64), 0.05, 1))
    assert not np.array_equal(evaluation_masks(4, (64, 64), 0.05, 1), evaluation_masks(4, (64, 64), 0.05, 2))
    # the first masks do not depend on how many slots are evaluated
    np.testing.assert_array_equal(evaluation_masks(4, (64, 64), 0.05, 1)[:2], evaluation_masks(2, (64, 64), 0.05, 1))
    with pytest.raises(ValueError, match="sensing ratio"):
        n_sensed(0.0, (64, 64))


def test_metrics_by_hand():
    truth = np.zeros((1, 1, 2, 2))
    recon = np.array([[[[1.0, 0.0], [0.0, 3.0]]]])
    mask = np.array([[[True, False], [False, False]]])
    m = metrics(truth, recon, mask)
    assert m["mse_db2"] == pytest.approx((1 + 9) / 4)
    assert m["mse_unobserved_db2"] == pytest.approx(9 / 3)
    assert m["rmse_db"] == pytest.approx(np.sqrt(2.5))
    # truth 0 dBm = 1 mW; recon 1 dBm = 1.2589 mW, 3 dBm = 1.9953 mW
    assert m["nmse"] == pytest.approx(((10**0.1 - 1) ** 2 + (10**0.3 - 1) ** 2) / 4, rel=1e-9)


def test_validate_zeroes_unsensed_values():
    obs = GOOD_OBS.copy()
    obs[:, :, 0, 0] = np.nan
    clean, m = validate_inputs(obs, GOOD_MASK)
    assert m.shape == obs.shape and np.isfinite(clean).all() and (clean[~m] == 0).all()
