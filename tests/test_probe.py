"""The fixed-noise probe of a learned planner's state dependence (laeutils.planning.probe, issue 24)."""
import numpy as np
import pytest
import torch

from laeutils.planning.networks import ENCODERS, Actor
from laeutils.planning.probe import fixed_noise_pretanh, state_dependence


def _actor(head: str) -> Actor:
    torch.manual_seed(0)
    return Actor(ENCODERS["cnn"](2, 4, 8, 2), n_agents=2, action_dim=2, head=head, hidden=16, steps=3)


def _inputs(b: int, same: bool):
    torch.manual_seed(1)
    o = torch.randn(1 if same else b, 2, 2, 8, 8).expand(b, -1, -1, -1, -1)
    return o, torch.eye(2)[torch.zeros(b, dtype=torch.long)]


def test_one_draw_is_shared_by_every_state():
    actor = _actor("diffusion")
    o, ids = _inputs(5, same=True)
    pre = fixed_noise_pretanh(actor, o, ids, None, seeds=[0, 1, 2])
    assert pre.shape == (3, 5, 2)
    np.testing.assert_allclose(pre, pre[:, :1].repeat(5, axis=1), atol=1e-6)  # identical states: identical samples
    assert np.abs(pre[0] - pre[1]).max() > 1e-3  # another draw, another sample
    np.testing.assert_array_equal(pre, fixed_noise_pretanh(actor, o, ids, None, seeds=[0, 1, 2]))  # reproducible


def test_a_deterministic_actor_gives_one_draw_equal_to_its_forward():
    actor = _actor("deterministic")
    o, ids = _inputs(4, same=False)
    pre = fixed_noise_pretanh(actor, o, ids, None, seeds=range(5))
    assert pre.shape == (1, 4, 2)
    torch.testing.assert_close(torch.from_numpy(pre[0]), actor.pretanh(o, ids).detach())


def test_state_dependence_by_hand():
    # 2 draws, 4 states, 1 axis; a = tanh(pre). Draw 0: moves rint(2a) = [1, 1, 1, 0]; draw 1: [1, 1, 1, 1].
    a = np.array([[[0.3], [0.3], [0.3], [0.1]], [[0.4], [0.4], [0.4], [0.4]]])
    d = state_dependence(np.arctanh(a), max_move=2)
    assert d["action_std_states"] == pytest.approx((np.std([0.3, 0.3, 0.3, 0.1]) + 0.0) / 2)
    assert d["action_std_noise"] == pytest.approx(np.mean([0.05, 0.05, 0.05, 0.15]))  # std of 2 values = half the gap
    assert d["move_off_mode_share"] == pytest.approx((1 / 4 + 0) / 2)
    assert d["distinct_moves"] == pytest.approx(1.5) and d["saturated_share"] == 0.0
    assert (d["draws"], d["states"]) == (2, 4)


def test_a_state_blind_policy_scores_zero_across_states():
    pre = np.random.default_rng(0).normal(size=(6, 1, 2)).repeat(10, axis=1)  # noise only, one move per draw
    d = state_dependence(pre, max_move=2)
    assert d["action_std_states"] == pytest.approx(0.0, abs=1e-12) and d["move_off_mode_share"] == 0.0
    assert d["distinct_moves"] == 1.0 and d["action_std_noise"] > 0.1


def test_a_wrong_shape_is_refused():
    with pytest.raises(ValueError, match=r"expected \[K draws, B states, A axes\]"):
        state_dependence(np.zeros((4, 2)), max_move=2)
