"""Training diagnostics: values by hand, and a deliberately collapsing run is flagged."""
import math

import numpy as np
import pytest
import torch

from laeutils.planning import diagnostics as G
from laeutils.planning.maddpg import pretanh_excess
from laeutils.planning.trainer import Trainer
from tests.configs import planner_config
from tests.test_madp import _cartography_env


def test_rollout_stats_by_hand():
    # 2 slots, 3 episodes, 1 UAV, 2 axes; max_move 2
    noiseless = np.array([[[[1.0, 0.0]], [[1.0, 0.0]], [[1.0, 0.0]]],       # slot 0: the same action everywhere
                          [[[0.0, 0.0]], [[0.5, 0.0]], [[-0.5, 0.0]]]])    # slot 1: state-dependent
    executed = noiseless.copy()
    executed[1, 0, 0, 0] = 0.3  # rounds to 1 cell instead of 0: one executed move of 6 differs
    s = G.rollout_stats(noiseless, 2 * noiseless, executed, max_move=2)
    assert s["diagnostics/saturated_share"] == pytest.approx(3 / 12)
    assert s["diagnostics/action_std_min_slot"] == 0.0
    assert s["diagnostics/action_std_mean"] == pytest.approx(np.std([0, 0.5, -0.5]) / 2 / 2)
    assert s["diagnostics/distinct_move_sequences"] == 2  # episode 0 now flies episode 1's moves (2, 1)
    assert s["diagnostics/executed_differs_share"] == pytest.approx(1 / 6)
    assert s["diagnostics/mean_abs_pretanh"] == pytest.approx(2 * np.abs(noiseless).mean())


def test_discounted_returns_and_value_stats_by_hand():
    g = G.discounted_returns(np.array([[1.0], [2.0], [4.0]]), 0.5)
    np.testing.assert_allclose(g[:, 0], [1 + 0.5 * 2 + 0.25 * 4, 2 + 0.5 * 4, 4])
    v = G.value_stats(np.array([[1.0], [3.0]]), np.array([[0.0], [1.0]]))
    assert v["diagnostics/q_minus_return"] == pytest.approx(1.5) and v["diagnostics/q_return_rmse"] == pytest.approx(np.sqrt(2.5))


def test_a_collapsing_configuration_is_flagged(tmp_path):
    """The recipe before the fix, with a large actor step: one critic, no delay, no penalty, no clipping, no
    exploration after the start. Within a few iterations its actions saturate and the flags say so."""
    cfg = planner_config(encoder="cnn", actor_head="deterministic", episodes=40, n_envs=4, pool=4, width=4, dim=8,
                       hidden=16, batch_size=8, learning_starts=8, actor_starts=8, buffer_size=256, seed=0,
                       lr_actor=0.05, twin_critics=False, policy_delay=1, target_noise=0.0, max_grad_norm=0.0,
                       pretanh_penalty=0.0, explore_sigma=0.0, explore_sigma_min=0.0, reward_baseline="none",
                       position_inputs=False, updates_per_step=4)
    trainer = Trainer(_cartography_env(), np.arange(3), cfg).train(progress=False, live_log=tmp_path / "d.csv")
    flags = G.collapse_flags(trainer.log[-1])
    assert any(f.startswith("saturated") for f in flags), (flags, trainer.log[-1])
    text = (tmp_path / "d.csv").read_text().splitlines()
    assert len(text) == 1 + len(trainer.log) and "diagnostics_saturated_share" in text[0]


def test_flags_stay_quiet_on_a_healthy_row():
    row = {"diagnostics/saturated_share": 0.05, "diagnostics/action_std_min_slot": 0.2,
           "diagnostics/distinct_move_sequences": 8, "diagnostics/executed_differs_share": 0.3, "charts/explore_sigma": 0.2}
    assert G.collapse_flags(row) == []


def test_the_pretanh_excess_by_hand():
    pre = torch.tensor([0.5, -2.0, 3.0])
    assert pretanh_excess(pre, 1.0).item() == pytest.approx((0 + 1 + 4) / 3)
    assert pretanh_excess(pre, 0.0).item() == pytest.approx((0.25 + 4 + 9) / 3)  # free 0: the plain squared penalty


def test_the_excess_penalty_keeps_the_collapsing_configuration_off_saturation(tmp_path):
    """The configuration above, with only the penalty on the pre-tanh excess over atanh(0.8) added: its actions
    stay below the saturation threshold, although every move (up to 0.8 · max_move, rounded) stays reachable."""
    cfg = planner_config(encoder="cnn", actor_head="deterministic", episodes=40, n_envs=4, pool=4, width=4, dim=8,
                       hidden=16, batch_size=8, learning_starts=8, actor_starts=8, buffer_size=256, seed=0,
                       lr_actor=0.05, twin_critics=False, policy_delay=1, target_noise=0.0, max_grad_norm=0.0,
                       pretanh_penalty=1.0, pretanh_free=math.atanh(0.8), explore_sigma=0.0,
                       explore_sigma_min=0.0, reward_baseline="none", position_inputs=False, updates_per_step=4)
    trainer = Trainer(_cartography_env(), np.arange(3), cfg).train(progress=False)
    assert trainer.log[-1]["diagnostics/saturated_share"] < 0.2, trainer.log[-1]
