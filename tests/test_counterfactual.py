"""Counterfactual critic targets (MADDPGConfig.counterfactual_moves, issue 24): the moves tried beside the executed
one are scored as a step of the environment would score them, and a run with them resumes bit-identically."""
import copy

import numpy as np
import pytest
import torch

from laeutils.params import ParamError
from laeutils.planning.maddpg import MADDPG, Trainer


def _env():
    from tests.test_madp import _cartography_env

    return _cartography_env(n_uavs=2)


def _cfg(**kw):
    from tests.test_madp import _small_cfg

    return _small_cfg(**{"counterfactual_moves": 3, **kw})


def test_each_counterfactual_is_the_executed_step_with_one_uav_moved_otherwise_and_scored_as_a_step_would_be():
    tr = Trainer(_env(), np.arange(3), _cfg(reward_baseline="none"))
    env = tr.env
    env.reset(np.array([0, 1, 2]))
    env.step(np.zeros((3, 2, 2)))  # away from slot 0, so the moves start from a mid-episode state
    before = env.positions.copy()
    a = np.array([[[0.5, -0.5], [1.0, 0.0]], [[0.0, 0.0], [-1.0, 1.0]], [[0.2, 0.9], [0.0, -0.6]]])
    twin = copy.deepcopy(env)
    env.step(a)
    a_cf, r_cf = tr._counterfactuals(before, a, None)
    assert a_cf.shape == (3, 3, 2, 2) and r_cf.shape == (3, 3)
    for e in range(3):  # some UAV u flies K distinct whole-cell moves; every other UAV its executed move
        ok = [u for u in range(2) if np.array_equal(np.delete(a_cf[e], u, axis=1),
                                                     np.broadcast_to(np.delete(a[e].astype(np.float32), u, axis=0), (3, 1, 2)))]
        assert ok, "one UAV per episode flies the other moves; the others keep their executed moves"
        moves = a_cf[e, :, ok[0]] * env.max_move
        assert np.array_equal(moves, np.rint(moves)) and np.abs(moves).max() <= env.max_move
        assert len({tuple(m) for m in moves}) == 3, "the K moves are drawn without replacement"
    for k in range(3):  # r' of alternative k = what stepping the same slot with that joint action gives
        other = copy.deepcopy(twin)
        _, r, _ = other.step(a_cf[:, k].astype(np.float64))
        np.testing.assert_allclose(r_cf[:, k], tr.cfg.reward_scale * r, rtol=1e-6)


def test_the_static_baseline_and_the_warm_up_std_apply_to_the_counterfactual_rewards_as_to_the_executed_ones():
    tr = Trainer(_env(), np.arange(3), _cfg(learning_starts=8, actor_starts=8)).train(progress=False, stop_after=2)
    assert tr.reward_std is not None
    n = tr.buffer.size
    r, r_cf, a, a_cf = (tr.buffer.arrays[k][:n] for k in ("r", "r_cf", "a", "a_cf"))
    same = (np.rint(a_cf * tr.env.max_move) == np.rint(np.clip(a, -1, 1) * tr.env.max_move)[:, None]).all(axis=(2, 3))
    assert same.any(), "some drawn move equals the executed one"
    np.testing.assert_allclose(r_cf[same], np.broadcast_to(r[:, None], r_cf.shape)[same], rtol=1e-5, atol=1e-6)


def test_the_critics_fit_the_counterfactual_targets_and_a_run_resumes_bit_identically(tmp_path):
    cfg = _cfg(actor_starts=4)
    straight = Trainer(_env(), np.arange(3), cfg).train(progress=False)
    assert straight.buffer.arrays["a_cf"].any()
    assert any("losses/counterfactual_loss" in r for r in straight.log)
    ckpt = tmp_path / "resume.pt"
    Trainer(_env(), np.arange(3), cfg).train(ckpt, checkpoint_every=2, progress=False, stop_after=3)
    resumed = Trainer(_env(), np.arange(3), cfg).train(ckpt, checkpoint_every=2, progress=False)
    assert [r.get("losses/counterfactual_loss") for r in resumed.log] == \
        [r.get("losses/counterfactual_loss") for r in straight.log]
    for x, y in zip(straight.agent.critics.state_dict().values(), resumed.agent.critics.state_dict().values()):
        assert torch.equal(x, y)


def test_the_counterfactual_loss_is_zero_when_q_differences_equal_the_reward_differences():
    """Q(s, a') − Q(s, a) = r' − r exactly: a critic whose Q is the immediate learning reward plus y − r."""
    agent = MADDPG(_cfg(), (2, 5, 4, 4), (2, 4, 4, 4), 2)
    b, k = 3, 2
    batch = {"s": torch.zeros(b, 2, 4, 4, 4), "a": torch.zeros(b, 2, 2), "r": torch.tensor([0.5, -1.0, 2.0]),
             "a_cf": torch.ones(b, k, 2, 2) * 0.5, "r_cf": torch.tensor([[1.0, 1.0], [0.0, 0.0], [-2.0, -2.0]]),
             "c": torch.zeros(b, 2, 2)}
    y = torch.tensor([[3.0, 3.0], [1.0, 1.0], [0.0, 0.0]])  # r + continuation; continuation = y − r

    def critic(s, a, ids, c):  # Q = r' + (y − r) for the counterfactual rows: its value depends on the batch row
        return (batch["r_cf"][:, :1] + (y - batch["r"][:, None])[:, :1]).repeat_interleave(k * 2, dim=0)

    assert agent._counterfactual_loss(critic, batch, y).item() == pytest.approx(0.0)


def test_counterfactual_moves_are_checked():
    with pytest.raises(ParamError, match="counterfactual_moves' = -1"):
        _cfg(counterfactual_moves=-1)
    with pytest.raises(ParamError, match="has 25 moves"):
        Trainer(_env(), np.arange(3), _cfg(counterfactual_moves=26))
