"""RecMAE-TPS (laeutils.reconstruction.recmae_residual): the batched spline is scipy's, the model starts as the
spline, its inputs are what it is told, training lowers the error below the spline's, and its checkpoints
round-trip and refuse to be mistaken for RecMAE's."""
import copy

import numpy as np
import pytest
import torch

from laeutils.core.checkpoint import CheckpointError
from laeutils.reconstruction import recmae_residual as RT
from laeutils.reconstruction.interpolators import TPSReconstructor
from laeutils.reconstruction.learned import Normaliser, random_pixel_masks
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor

CFG = dict(frames=4, size=(16, 16), patch=(2, 4, 4), dim=16, encoder_layers=1, decoder_layers=1, heads=2,
           mlp_ratio=2.0)


def smooth_slots(n: int, seed: int = 0) -> np.ndarray:
    """[n, 4, 16, 16] dBm: a random plane, a moving bump, and a fixed 4 x 4 "building" 8 dB down in every slot:
    the structure a spline of sparse readings smooths over and a learned model can know."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:16, 0:16]
    building = np.where((yy >= 6) & (yy < 10) & (xx >= 6) & (xx < 10), -8.0, 0.0)
    out = np.empty((n, 4, 16, 16), np.float32)
    for i in range(n):
        a, b, c = rng.normal(size=3)
        for t in range(4):
            cy, cx = 3 + 3 * t, rng.uniform(3, 12)
            out[i, t] = -80 + a * xx / 4 + b * yy / 4 + 4 * c * np.exp(-((yy - cy) ** 2 + (xx - cx) ** 2) / 6) + building
    return out


@pytest.mark.parametrize("rho", [0.1, 0.05, 0.03])
def test_tps_batch_is_scipys_thin_plate_spline(rho):
    # float32 readings: the API hands every reconstructor float32 values (api.validate_inputs)
    values = torch.from_numpy(np.random.default_rng(1).normal(-80, 6, (3, 5, 64, 64)).astype(np.float32)).double()
    mask = random_pixel_masks(3, (64, 64), rho, torch.Generator().manual_seed(2))
    ours = RT.tps_batch(values, mask).numpy()
    ref = TPSReconstructor(4.0).reconstruct(values.numpy(), mask.numpy(), dtype=np.float64)
    assert np.abs(ours - ref).max() < 1e-6  # dB, both float64
    m = np.broadcast_to(mask.numpy()[:, None], ours.shape)
    assert np.abs(ours[m] - values.numpy()[m]).max() < 1e-8  # interpolates the readings


def test_tps_batch_reproduces_a_plane_and_commutes_with_the_normalisation():
    yy, xx = np.mgrid[0:16, 0:16]
    plane = torch.from_numpy(np.broadcast_to(-70 + 0.5 * xx - 0.25 * yy, (2, 3, 16, 16)).copy()).double()
    mask = random_pixel_masks(2, (16, 16), 0.1, torch.Generator().manual_seed(0))
    assert torch.allclose(RT.tps_batch(plane, mask), plane, atol=1e-9)
    values = torch.randn(2, 3, 16, 16, dtype=torch.float64) * 5 - 80
    a = RT.tps_batch((values + 80) / 5, mask)
    assert torch.allclose(a, (RT.tps_batch(values, mask) + 80) / 5, atol=1e-9)


def test_tps_batch_few_sensors_give_the_mean_and_unequal_counts_are_refused():
    values = torch.randn(2, 3, 8, 8)
    mask = torch.zeros(2, 8, 8, dtype=torch.bool)
    mask[:, 0, :3] = True  # 3 sensed cells: too few for a plane, the mean as in TPSReconstructor
    expect = values[:, :, 0, :3].mean(-1)[..., None, None].expand_as(values)
    assert torch.allclose(RT.tps_batch(values, mask), expect, atol=1e-6)
    mask[1, 5, 5] = True
    with pytest.raises(ValueError, match="same number of sensed cells"):
        RT.tps_batch(values, mask)
    with pytest.raises(ValueError, match="senses no cell"):
        RT.tps_batch(values, torch.zeros(2, 8, 8, dtype=torch.bool))


def test_model_input_channels():
    values, prior = torch.randn(2, 4, 16, 16), torch.randn(2, 4, 16, 16)
    mask = random_pixel_masks(2, (16, 16), 0.1, torch.Generator().manual_seed(0))
    x = RT.model_input(values, mask, prior)
    assert x.shape == (2, 3, 4, 16, 16)
    m = mask[:, None].expand_as(values)
    assert torch.equal(x[:, 0][m], values[m]) and (x[:, 0][~m] == 0).all()  # unsensed cells read 0
    assert torch.equal(x[:, 1], m.float()) and torch.equal(x[:, 2], prior)


def test_untrained_model_is_the_spline_and_the_prior_reaches_dropped_tokens():
    torch.manual_seed(0)
    model = RT.RecMAETPS(**CFG)
    x = torch.randn(2, 3, 4, 16, 16)
    pred, dropped = model(x, 0.75, torch.Generator().manual_seed(0))
    assert pred.shape == (2, 32, 32) and dropped.sum().item() == 2 * 24 and (pred == 0).all()
    torch.nn.init.normal_(model.head.weight)
    gen = lambda: torch.Generator().manual_seed(3)  # noqa: E731 - the same token mask both times
    x2 = x.clone()
    x2[:, 2] += 1.0  # change the prior channel only
    a, d = model(x, 0.75, gen())
    b, _ = model(x2, 0.75, gen())
    assert (a - b)[d].abs().amax() > 0  # dropped tokens see the prior through the decoder


def test_reconstructor_untrained_equals_tps_and_keeps_the_readings():
    slots = smooth_slots(3)
    mask = random_pixel_masks(3, (16, 16), 0.1, torch.Generator().manual_seed(4)).numpy()
    torch.manual_seed(0)
    rec = RT.RecMAETPSReconstructor(RT.RecMAETPS(**CFG), Normaliser(-80.0, 5.0), cell_m=4.0, r_patch=0.75)
    obs = np.where(mask[:, None], slots, np.nan)
    out = rec.reconstruct(obs, mask)
    tps = TPSReconstructor(4.0).reconstruct(obs, mask)
    assert np.abs(out - tps).max() < 1e-4  # dB: zero residual (float32 round trip of the normalisation)
    m = np.broadcast_to(mask[:, None], slots.shape)
    assert np.array_equal(out[m], slots[m])
    with pytest.raises(ValueError, match=r"trained on slots of \[T, H, W\]"):
        rec.reconstruct(obs[:, :2], mask)


@pytest.fixture
def tiny_params(params):
    p = copy.deepcopy(params)
    p["grid"]["area_m"], p["dataset"]["frames_per_slot"] = 64.0, 4  # 16 x 16 cells, 4 frames
    p["recmae"].update(patch_size=[2, 4, 4], embed_dim=16, encoder_layers=1, decoder_layers=1, heads=2)
    p["recmae_tps"].update(epochs=30, batch_size=8, lr=3e-3, warmup_epochs=1, checkpoint_every=10,
                           train_sensing_ratios=[0.1, 0.05], r_patch=0.5)
    return p


def test_training_beats_the_spline_resumes_and_round_trips(tiny_params, tmp_path):
    train = smooth_slots(32)
    ck = tmp_path / "ck.pt"
    model, norm, hist = RT.train_recmae_tps(tiny_params, train, ck, progress=False)
    first, last = hist[0], hist[-1]
    assert first["mse_unobserved_db2"] == pytest.approx(first["tps_mse_unobserved_db2"], rel=0.05)  # starts as TPS
    assert last["mse_unobserved_db2"] < 0.9 * last["tps_mse_unobserved_db2"]  # learned what the spline misses (~0.75x)
    # an interrupted run resumes to the same weights
    ck2 = tmp_path / "ck2.pt"
    RT.train_recmae_tps(tiny_params, train, ck2, progress=False, stop_after_epochs=10)
    again, _, _ = RT.train_recmae_tps(tiny_params, train, ck2, progress=False)
    assert all(torch.equal(a, b) for a, b in zip(model.state_dict().values(), again.state_dict().values()))
    rec = RT.RecMAETPSReconstructor.from_checkpoint(ck, cell_m=4.0, r_patch=0.5)
    mask = random_pixel_masks(2, (16, 16), 0.1, torch.Generator().manual_seed(9)).numpy()
    obs = np.where(mask[:, None], train[:2], np.nan)
    direct = RT.RecMAETPSReconstructor(model, norm, cell_m=4.0, r_patch=0.5).reconstruct(obs, mask)
    assert np.array_equal(rec.reconstruct(obs, mask), direct)
    with pytest.raises(RuntimeError, match="Unexpected key"):  # RecMAE's loader refuses the extra prior embedding
        RecMAEReconstructor.from_checkpoint(ck, r_patch=0.5)


def test_a_recmae_checkpoint_is_not_taken_for_recmae_tps(params, tmp_path):
    from laeutils.reconstruction.recmae_fit import train_recmae

    p = copy.deepcopy(params)
    p["grid"]["area_m"], p["dataset"]["frames_per_slot"] = 64.0, 4
    p["recmae"].update(patch_size=[2, 4, 4], embed_dim=16, encoder_layers=1, decoder_layers=1, heads=2, epochs=1,
                       warmup_epochs=0)
    train_recmae(p, smooth_slots(8), tmp_path / "rm.pt", progress=False)
    with pytest.raises(ValueError, match="not a RecMAE-TPS checkpoint"):
        RT.RecMAETPSReconstructor.from_checkpoint(tmp_path / "rm.pt", cell_m=4.0, r_patch=0.5)
    with pytest.raises(CheckpointError):
        RT.RecMAETPSReconstructor.from_checkpoint(tmp_path / "missing.pt", cell_m=4.0, r_patch=0.5)


def test_variant_claims_hold_only_below_every_rival():
    from laeutils.reporting.reconstruction import variant_claims

    def row(m, rho, mse):
        return {"method": m, "rho": rho, "mse_db2": mse, "mse_db2_std": 0.01}

    summary = [row("V", 0.1, 0.30), row("Kriging", 0.1, 0.40), row("TPS", 0.1, 0.50),
               row("V", 0.03, 0.90), row("Kriging", 0.03, 1.20), row("TPS", 0.03, 0.80)]
    lines = variant_claims(summary, "V", ("Kriging", "TPS"), train_s={"V": 120.0})
    assert lines[0].startswith("- ρ = 10%: V below Kriging and TPS — holds")
    assert "+25.0% against Kriging" in lines[0]  # (0.40 − 0.30) / 0.40
    assert lines[1].startswith("- ρ = 3%: V below Kriging and TPS — does not hold")
    assert "-12.5% against TPS" in lines[1]  # (0.80 − 0.90) / 0.80
    assert lines[2] == ("- Training time on this machine: V 2.0 min; its inference includes the spline "
                        "(`results/timings/table_II_time.md`).")
