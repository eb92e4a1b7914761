import copy

import numpy as np
import pytest
import torch

from laeutils.core.checkpoint import load_checkpoint
from laeutils.reconstruction.ae import AEReconstructor, CompletionAE, ae_input, train_ae
from laeutils.reconstruction.learned import Normaliser


def test_shapes_through_the_autoencoder():
    m = CompletionAE(frames=16, width=8, latent=16)
    x = ae_input(torch.randn(3, 16, 64, 64), torch.rand(3, 64, 64) < 0.1)
    assert x.shape == (3, 17, 64, 64)
    assert m.encoder(x).shape == (3, 16, 8, 8)  # three 2x poolings: 64 -> 8 cells
    assert m(x).shape == (3, 16, 64, 64)


def test_input_zeroes_unsensed_values_and_appends_the_mask():
    v = torch.randn(2, 4, 8, 8)
    mask = torch.zeros(2, 8, 8, dtype=torch.bool)
    mask[:, 2, 3] = True
    x = ae_input(v, mask)
    assert torch.equal(x[:, 4], mask.float())
    assert (x[:, :4][:, :, ~mask[0]] == 0).all()
    assert torch.equal(x[:, :4, 2, 3], v[:, :, 2, 3])


def test_overfits_one_batch():
    torch.manual_seed(0)
    m = CompletionAE(frames=4, width=8, latent=32)
    yy, xx = torch.meshgrid(torch.arange(16.0), torch.arange(16.0), indexing="ij")
    bump = lambda cx, cy: torch.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / 18)  # noqa: E731
    target = torch.stack([torch.stack([bump(4 + t, 5) - bump(11, 10 - t) for t in range(4)]),
                          torch.stack([bump(8, 3 + t) + bump(2 + t, 12) for t in range(4)])])
    mask = torch.rand(2, 16, 16, generator=torch.Generator().manual_seed(2)) < 0.3
    x = ae_input(target, mask)
    opt = torch.optim.Adam(m.parameters(), lr=3e-3)
    losses = []
    for _ in range(300):
        loss = ((m(x) - target) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < losses[0] / 10


@pytest.fixture
def ae_params(params):
    p = copy.deepcopy(params)
    p["dataset"]["frames_per_slot"] = 4
    p["ae"].update(width=4, latent=8, epochs=3, batch_size=4, warmup_epochs=1, checkpoint_every=1)
    return p


def test_train_resume_and_checkpoint_round_trip(ae_params, tmp_path):
    rng = np.random.default_rng(0)
    maps = (-70 + 5 * rng.standard_normal((8, 4, 64, 64))).astype(np.float32)
    full, norm, _ = train_ae(ae_params, maps, tmp_path / "a.pt", progress=False)
    train_ae(ae_params, maps, tmp_path / "b.pt", progress=False, stop_after_epochs=1)
    resumed, _, hist = train_ae(ae_params, maps, tmp_path / "b.pt", progress=False)
    assert [h["epoch"] for h in hist] == [1, 2, 3] and load_checkpoint(tmp_path / "b.pt")["epoch"] == 3
    for a, b in zip(full.state_dict().values(), resumed.state_dict().values()):
        assert torch.equal(a, b)
    mask = np.zeros((2, 64, 64), bool)
    mask[:, ::6, ::6] = True
    out_a = AEReconstructor(full, norm).reconstruct(maps[:2], mask)
    out_b = AEReconstructor.from_checkpoint(tmp_path / "a.pt").reconstruct(maps[:2], mask)
    np.testing.assert_array_equal(out_a, out_b)
    assert out_a.shape == (2, 4, 64, 64) and np.isfinite(out_a).all()


def test_time_varying_masks_are_refused():
    rec = AEReconstructor(CompletionAE(frames=2, width=4, latent=8), Normaliser(-70.0, 10.0))
    mask = np.zeros((1, 2, 16, 16), bool)
    mask[0, 0, 1, 1] = mask[0, 1, 2, 2] = True
    with pytest.raises(ValueError, match="same mask"):
        rec.reconstruct(np.full((1, 2, 16, 16), -70.0, np.float32), mask)
