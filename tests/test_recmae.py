import copy
import math

import numpy as np
import pytest
import torch

from laeutils.core.checkpoint import load_checkpoint
from laeutils.reconstruction import recmae as R
from laeutils.reconstruction.learned import Normaliser, random_pixel_masks
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor, model_input, recmae_loss, train_recmae


def tiny(**kw):
    torch.manual_seed(0)
    cfg = dict(frames=4, size=(16, 16), patch=(2, 4, 4), dim=16, encoder_layers=1, decoder_layers=1, heads=2,
               mlp_ratio=2.0)
    cfg.update(kw)
    return R.RecMAE(**cfg)


def test_sincos_table_matches_the_formula():
    pe = R.sincos_table(5, 8)
    assert pe.shape == (5, 8)
    # n = 0: sin 0 = 0 on even, cos 0 = 1 on odd columns
    assert torch.equal(pe[0], torch.tensor([0.0, 1.0] * 4))
    # D = 8, k = 1: frequency 10000^(2/8) = 10, so PE[3, 2] = sin(3/10), PE[3, 3] = cos(3/10)
    assert pe[3, 2].item() == pytest.approx(math.sin(0.3), abs=1e-7)
    assert pe[3, 3].item() == pytest.approx(math.cos(0.3), abs=1e-7)
    assert pe[4, 6].item() == pytest.approx(math.sin(4 / 10000 ** (6 / 8)), abs=1e-7)


@pytest.mark.parametrize("ratio,keep", [(0.75, 128), (0.9, 51), (0.0, 512), (0.5, 256)])
def test_exact_token_counts(ratio, keep):
    ids, dropped = R.random_token_mask(3, 512, ratio, torch.Generator().manual_seed(0))
    assert ids.shape == (3, keep)
    assert (dropped.sum(1) == 512 - keep).all()
    assert (~dropped).gather(1, ids).all()  # the kept ids are exactly the not-dropped tokens
    assert (ids.diff(dim=1) > 0).all()  # sorted, no duplicates


def test_patchify_round_trip_and_token_order():
    x = torch.randn(2, 16, 64, 64)
    p = R.patchify(x, (2, 8, 8))
    assert p.shape == (2, 512, 128)
    assert torch.equal(R.unpatchify(p, (2, 8, 8), (16, 64, 64)), x)
    # token n = (t', h', w') in row-major order, as Conv3d(...).flatten(2) orders its outputs
    n = 1 * 64 + 2 * 8 + 3
    assert torch.equal(p[0, n].reshape(2, 8, 8), x[0, 2:4, 16:24, 24:32])


def test_shapes_through_every_module():
    m = R.RecMAE(frames=16, size=(64, 64), patch=(2, 8, 8), dim=32, encoder_layers=1, decoder_layers=1, heads=2,
                 mlp_ratio=4.0)
    assert m.n_tokens == 512 and m.pos.shape == (1, 512, 32)
    x = torch.randn(3, 2, 16, 64, 64)
    assert m.embed(x).shape == (3, 32, 8, 8, 8)
    h, ids, dropped = m.encode(x, 0.75)
    assert h.shape == (3, 128, 32) and ids.shape == (3, 128) and dropped.shape == (3, 512)
    out = m.decode(h, ids)
    assert out.shape == (3, 512, 128)
    pred, _ = m(x, 0.0)
    assert pred.shape == (3, 512, 128)


def test_encoder_receives_exactly_the_visible_tokens():
    m = tiny()
    x = torch.randn(2, 2, 4, 16, 16)
    seen = {}
    m.encoder[0].register_forward_pre_hook(lambda mod, args: seen.setdefault("h", args[0].detach().clone()))
    gen = torch.Generator().manual_seed(5)
    _, ids, dropped = m.encode(x, 0.75, gen)
    z = m.embed(x).flatten(2).transpose(1, 2) + m.pos
    assert seen["h"].shape == (2, 8, 16)  # 32 tokens, 24 dropped
    assert torch.allclose(seen["h"], torch.stack([z[b, ids[b]] for b in range(2)]))


def test_pixel_mask_is_identical_along_time():
    mask = random_pixel_masks(4, (16, 16), 0.1, torch.Generator().manual_seed(1))
    assert (mask.sum((1, 2)) == round(0.1 * 256)).all()
    x = model_input(torch.randn(4, 6, 16, 16), mask)
    assert x.shape == (4, 2, 6, 16, 16)
    assert (x[:, 1] == x[:, 1, :1]).all()  # the mask channel is the same in every frame
    assert (x[:, 0][x[:, 1] == 0] == 0).all()  # unsensed values are the neutral 0


def test_tiny_model_overfits_one_batch():
    m = tiny(dim=32)
    slots = (torch.randn(4, 4, 16, 16, generator=torch.Generator().manual_seed(0)) * 0.5
             + torch.linspace(-1, 1, 16)[None, None, :, None])
    opt = torch.optim.AdamW(m.parameters(), lr=3e-3)
    losses = []
    for step in range(300):
        gen = torch.Generator().manual_seed(0)  # the same masks every step: one fixed batch
        loss, _ = recmae_loss(m, slots, torch.arange(4), gen, 0.5, 0.0, 1.0)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < losses[0] / 10


@pytest.fixture
def tiny_params(params):
    p = copy.deepcopy(params)
    p["dataset"]["frames_per_slot"] = 4
    p["recmae"].update(patch_size=[2, 16, 16], embed_dim=16, epochs=4, batch_size=4, warmup_epochs=1,
                       checkpoint_every=1)
    return p


def _maps(n=8):
    rng = np.random.default_rng(0)
    return (-70 + 5 * rng.standard_normal((n, 4, 64, 64))).astype(np.float32)


def test_resume_equals_uninterrupted_run(tiny_params, tmp_path):
    maps = _maps()
    full, _, _ = train_recmae(tiny_params, maps, tmp_path / "a.pt", progress=False)
    train_recmae(tiny_params, maps, tmp_path / "b.pt", progress=False, stop_after_epochs=2)
    assert load_checkpoint(tmp_path / "b.pt")["epoch"] == 2
    resumed, _, hist = train_recmae(tiny_params, maps, tmp_path / "b.pt", progress=False)
    assert [h["epoch"] for h in hist] == [1, 2, 3, 4]
    for (k, a), (_, b) in zip(full.state_dict().items(), resumed.state_dict().items()):
        assert torch.equal(a, b), k


def test_checkpoint_with_other_config_is_refused(tiny_params, tmp_path):
    train_recmae(tiny_params, _maps(), tmp_path / "c.pt", progress=False, stop_after_epochs=1)
    tiny_params["recmae"]["lr"] = 0.5
    with pytest.raises(ValueError, match="another configuration"):
        train_recmae(tiny_params, _maps(), tmp_path / "c.pt", progress=False)


def test_checkpoint_round_trip_gives_identical_outputs(tiny_params, tmp_path):
    maps = _maps()
    model, norm, _ = train_recmae(tiny_params, maps, tmp_path / "m.pt", progress=False)
    mask = np.zeros((2, 64, 64), bool)
    mask[:, ::5, ::5] = True
    a = RecMAEReconstructor(model, norm, r_patch=0.5).reconstruct(maps[:2], mask)
    b = RecMAEReconstructor.from_checkpoint(tmp_path / "m.pt", r_patch=0.5).reconstruct(maps[:2], mask)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (2, 4, 64, 64) and a.dtype == np.float32 and np.isfinite(a).all()
    # sensed cells keep their readings; unsensed values are never read
    np.testing.assert_array_equal(a[np.broadcast_to(mask[:, None], a.shape)], maps[:2][np.broadcast_to(mask[:, None], a.shape)])
    obs = maps[:2].copy()
    obs[~np.broadcast_to(mask[:, None], obs.shape)] = np.nan
    np.testing.assert_array_equal(b, RecMAEReconstructor(model, norm, r_patch=0.5).reconstruct(obs, mask))


def test_normaliser():
    n = Normaliser.fit(np.array([-80.0, -60.0]))
    assert (n.mean_dbm, n.std_db) == (-70.0, 10.0)


def test_checkpoint_with_other_config_can_restart(tiny_params, tmp_path):
    train_recmae(tiny_params, _maps(), tmp_path / "d.pt", progress=False, stop_after_epochs=1)
    tiny_params["recmae"]["lr"] = 0.5
    _, _, hist = train_recmae(tiny_params, _maps(), tmp_path / "d.pt", progress=False, on_mismatch="restart")
    assert [h["epoch"] for h in hist] == [1, 2, 3, 4]


def _slots(params, n, seed=0):
    rng = np.random.default_rng(seed)
    t, side = params["dataset"]["frames_per_slot"], int(params["grid"]["area_m"] / params["grid"]["cell_m"])
    return (-80 + 10 * rng.standard_normal((n, t, side, side))).astype(np.float32), rng.random((n, side, side)) < 0.1


def _reconstructors(params, r_patch, patch_draws):
    from laeutils.reconstruction.learned import Normaliser
    from laeutils.reconstruction.recmae_residual import RecMAETPS, RecMAETPSReconstructor

    torch.manual_seed(0)
    norm = Normaliser(-80.0, 10.0)
    kw = dict(r_patch=r_patch, patch_draws=patch_draws, batch_size=3)
    return [RecMAEReconstructor(R.RecMAE.from_params(params), norm, **kw),
            RecMAETPSReconstructor(RecMAETPS.from_params(params), norm, cell_m=params["grid"]["cell_m"], **kw)]


@pytest.mark.parametrize("r_patch,patch_draws", [(0.75, 1), (0.75, 3), (0.0, 1)])
def test_a_reconstruction_is_a_function_of_its_input(params, r_patch, patch_draws):
    """The same (observed, mask) gives the identical output alone, at another row, among other slots and
    across batch boundaries (the inference patch masks are shared by every slot, not drawn row by row).
    The planning-tuned RecMAE is a RecMAEReconstructor too."""
    obs, mask = _slots(params, 7)
    for rec in _reconstructors(params, r_patch, patch_draws):
        full = rec.reconstruct(obs, mask)
        alone = rec.reconstruct(obs[3:4], mask[3:4])
        mixed = rec.reconstruct(obs[[5, 6, 0, 3]], mask[[5, 6, 0, 3]])  # row 3 of 4, in the second batch of 3
        np.testing.assert_array_equal(full[3], alone[0], err_msg=rec.name)
        np.testing.assert_array_equal(full[3], mixed[3], err_msg=rec.name)
        np.testing.assert_array_equal(full[0], mixed[2], err_msg=rec.name)


def test_the_draws_average_the_single_draw_reconstructions(params):
    """K shared draws = the mean of the K one-draw reconstructions, each with its own shared mask."""
    obs, mask = _slots(params, 2, seed=1)
    rec = _reconstructors(params, 0.75, 3)[0]
    masks = R.shared_token_masks(3, rec.model.n_tokens, 0.75, rec.seed)
    assert torch.equal(rec.draws, masks) and len({tuple(m.tolist()) for m in masks}) == 3
    n_keep = rec.model.n_tokens - round(0.75 * rec.model.n_tokens)
    assert masks.shape == (3, n_keep)
    singles = []
    for ids in masks:
        one = _reconstructors(params, 0.75, 1)[0]
        one.draws = ids[None]
        singles.append(one.reconstruct(obs, mask))
    np.testing.assert_allclose(rec.reconstruct(obs, mask), np.mean(singles, axis=0), atol=1e-4)


def test_inference_draws_refuse_bad_settings(params):
    with pytest.raises(ValueError, match="patch_draws"):
        _reconstructors(params, 0.75, 0)
    with pytest.raises(ValueError, match="r_patch"):
        _reconstructors(params, 1.0, 1)
