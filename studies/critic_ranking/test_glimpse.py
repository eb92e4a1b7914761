"""The glimpse of the state at a post-move cell (studies/critic_ranking/glimpse.py): windows read where they should."""
import numpy as np
import pytest
import torch

from studies.critic_ranking.glimpse import GlimpseScorer, glimpse


def _ramp(h=8, w=10):
    """state[0, 0, r, c] = 100 r + c, so a sample's value names its cell."""
    r, c = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32), indexing="ij")
    return (100 * r + c)[None, None]


def test_a_window_at_an_integer_cell_reads_the_cells_around_it():
    g = glimpse(_ramp(), torch.tensor([[[3.0, 4.0]]]), radius=1)
    assert g.shape == (1, 1, 1, 3, 3)
    assert g[0, 0, 0].tolist() == [[203, 204, 205], [303, 304, 305], [403, 404, 405]]


def test_a_window_between_cells_is_bilinear_and_zero_outside_the_grid():
    g = glimpse(_ramp(), torch.tensor([[[2.5, 0.0], [0.0, 9.0]]]), radius=1)
    row = g[0, 0, 0, 1].tolist()
    assert row == pytest.approx([0.0, 250.0, 251.0], abs=1e-3), "row 2.5: (200 + 300) / 2; column −1 is outside"
    assert g[0, 0, 0, 0, 1].item() == pytest.approx(150.0) and g[0, 0, 0, 2, 2].item() == pytest.approx(351.0)
    assert g[0, 1, 0, 0].tolist() == pytest.approx([0.0, 0.0, 0.0], abs=1e-3), "row −1 lies outside the grid"
    assert g[0, 1, 0, 1, 2].item() == pytest.approx(0.0, abs=1e-3) and g[0, 1, 0, 1, 1].item() == pytest.approx(9.0)


def test_shapes_are_checked():
    with pytest.raises(ValueError, match=r"dest \[1, 2\] \[B, N, 2\]"):
        glimpse(_ramp(), torch.zeros(1, 2), radius=1)


def test_the_scorer_clips_the_post_move_cell_and_is_differentiable_in_the_action():
    torch.manual_seed(0)
    s = GlimpseScorer(in_ch=1, n_agents=2, grid=(8, 10), max_move=2, radius=2)
    state, pos, ids = _ramp() / 1000, torch.tensor([[0.0, 5.0]]), torch.tensor([[1.0, 0.0]])
    up_far, up = torch.tensor([[[-1.0, 0.0]]]), torch.tensor([[[-0.5, 0.0]]])  # 2 and 1 cells up from row 0
    a = torch.tensor([[[0.3, -0.2], [0.0, 0.5]]], requires_grad=True)
    q = s(state, torch.tensor([[4.0, 5.0]]), a, ids)
    assert q.shape == (1, 2)
    q.sum().backward()
    assert a.grad is not None and torch.isfinite(a.grad).all() and a.grad.abs().sum() > 0
    # rows above the grid are clipped to row 0: moving 2 or 1 cells up from row 0 lands on row 0, as a step does,
    # so both moves read the same window; only the action input itself tells them apart
    stay = s(state, pos, torch.zeros(1, 1, 2), ids)
    s.mlp[0].weight.data[:, -(2 + 2 + 2):-(2 + 2)] = 0.0  # silence the action input
    assert s(state, pos, up_far, ids).item() == pytest.approx(s(state, pos, up, ids).item())
    assert s(state, pos, up_far, ids).item() == pytest.approx(s(state, pos, torch.zeros(1, 1, 2), ids).item())
    assert stay.shape == (1, 1)


def test_glimpse_channels_keep_the_reconstructions_the_sensed_cells_and_the_latest_positions():
    from studies.critic_ranking.glimpse import glimpse_channels

    env = _env()
    env.reset([0, 1])
    s = env.state()  # [2, K=2, 4, 16, 16]
    f = glimpse_channels(s)
    assert f.shape == (2, 5, 16, 16) and f.dtype == np.float16
    np.testing.assert_array_equal(f[:, :2], s[:, :, 0].astype(np.float16))
    np.testing.assert_array_equal(f[:, 2:4], s[:, :, 1].astype(np.float16))
    np.testing.assert_array_equal(f[:, 4], s[:, -1, 2].astype(np.float16))
    with pytest.raises(ValueError, match=r"expected \[n, K, 4, H, W\]"):
        glimpse_channels(s[:, :, :3])


def _env():
    from tests.test_madp import _cartography_env

    return _cartography_env(n_uavs=2)
