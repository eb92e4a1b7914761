"""The glimpse of the state at a post-move cell (laeutils.planning.glimpse): windows read where they should."""
import numpy as np
import pytest
import torch

from laeutils.planning.glimpse import GlimpseScorer, glimpse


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


# --- the glimpse critic in MADDPG --------------------------------------------------------------------
def _env():
    from tests.test_madp import _cartography_env

    return _cartography_env(n_uavs=2)


def _cfg(**kw):
    from tests.test_madp import _small_cfg

    return _small_cfg(**{"critic": "glimpse", "glimpse_radius": 2, **kw})


def test_glimpse_channels_keep_the_reconstructions_the_sensed_cells_and_the_latest_positions():
    from laeutils.planning.glimpse import glimpse_channels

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


def test_agent_i_s_value_reads_the_full_state_at_its_own_post_move_cell_only():
    from laeutils.planning.maddpg import MADDPG

    cfg = _cfg()
    agent = MADDPG(cfg, (2, 5, 4, 4), (2, 4, 4, 4), 2, grid=(16, 16), max_move=2)
    s = torch.zeros(1, 2, 4, 4, 4)
    coords = torch.tensor([[[2.0, 2.0], [12.0, 12.0]]]) / 15  # UAV 0 at (2, 2), UAV 1 at (12, 12)
    a = torch.tensor([[[1.0, 0.0], [0.0, -1.0]]])  # post-move cells (4, 2) and (12, 10)
    f = torch.zeros(1, 5, 16, 16)
    q = agent._q_all(agent.critic, s, a, coords, f)
    near_1 = f.clone()
    near_1[0, :, 11:14, 9:12] = 3.0  # around UAV 1's post-move cell, more than 2 cells from UAV 0's
    q1 = agent._q_all(agent.critic, s, a, coords, near_1)
    assert q1[0, 0].item() == q[0, 0].item(), "UAV 0's window does not reach UAV 1's post-move cell"
    assert q1[0, 1].item() != q[0, 1].item()
    with pytest.raises(ValueError, match="pass the full-resolution channels f"):
        agent._q_all(agent.critic, s, a, coords)


def test_the_glimpse_critic_needs_coordinates_and_a_valid_radius():
    from laeutils.params import ParamError

    with pytest.raises(ParamError, match="position_inputs=False"):
        _cfg(position_inputs=False)
    with pytest.raises(ParamError, match="glimpse_radius' = 0"):
        _cfg(glimpse_radius=0)
    with pytest.raises(ParamError, match="'planner_training.critic' = 'cnn'"):
        _cfg().__class__(critic="cnn")


def test_a_glimpse_run_stores_full_states_resumes_bit_identically_and_saves_a_loadable_policy(tmp_path):
    from laeutils.planning.maddpg import Trainer
    from laeutils.planning.runs import load_policy, save_policy

    cfg = _cfg(actor_starts=4)
    straight = Trainer(_env(), np.arange(3), cfg).train(progress=False)
    assert straight.buffer.arrays["f"].shape[1:] == (5, 16, 16) and straight.buffer.arrays["f"].any()
    assert any("losses/qf_loss" in r for r in straight.log) and any("losses/actor_loss" in r for r in straight.log)
    ckpt = tmp_path / "resume.pt"
    Trainer(_env(), np.arange(3), cfg).train(ckpt, checkpoint_every=2, progress=False, stop_after=3)
    resumed = Trainer(_env(), np.arange(3), cfg).train(ckpt, checkpoint_every=2, progress=False)
    assert [r.get("losses/qf_loss") for r in resumed.log] == [r.get("losses/qf_loss") for r in straight.log]
    for x, y in zip(straight.agent.critics.state_dict().values(), resumed.agent.critics.state_dict().values()):
        assert torch.equal(x, y)
    save_policy(tmp_path / "policy.pt", straight, {"planner": "madp", "seed": 3})
    loaded = load_policy(tmp_path / "policy.pt").agent
    assert loaded.cfg.critic == "glimpse" and loaded.full_shape == (5, 16, 16)
    for x, y in zip(straight.agent.critic.state_dict().values(), loaded.critic.state_dict().values()):
        assert torch.equal(x, y)


def test_an_actor_with_a_local_view_reads_the_window_around_its_own_uav():
    from laeutils.planning.maddpg import MADDPG

    cfg = _cfg(actor_head="deterministic", actor_glimpse=True, critic="mlp")
    agent = MADDPG(cfg, (2, 5, 4, 4), (2, 4, 4, 4), 2, grid=(16, 16), max_move=2)
    assert agent.full_shape == (5, 16, 16) and agent.view_radius == 4  # glimpse_radius 2 + max_move 2
    o = torch.zeros(1, 2, 2, 5, 4, 4)
    c = torch.tensor([[[2.0, 2.0], [13.0, 13.0]]]) / 15
    f = torch.zeros(1, 5, 16, 16)
    pre = agent._pretanh(agent.actor, o, c, differentiable=False, f=f)
    near_1 = f.clone()
    near_1[0, :, 12:15, 12:15] = 3.0  # within 4 cells of UAV 1, more than 4 from UAV 0
    pre1 = agent._pretanh(agent.actor, o, c, differentiable=False, f=near_1)
    assert torch.equal(pre1[0, 0], pre[0, 0]) and not torch.equal(pre1[0, 1], pre[0, 1])
    with pytest.raises(ValueError, match="actor_glimpse"):
        agent._pretanh(agent.actor, o, c, differentiable=False)


def test_a_run_whose_actor_has_a_local_view_trains_and_its_policy_acts_in_the_env(tmp_path):
    from laeutils.planning.maddpg import LearnedPlanner, Trainer
    from laeutils.planning.planners import evaluate_planner
    from laeutils.planning.runs import load_policy, save_policy

    tr = Trainer(_env(), np.arange(3), _cfg(actor_glimpse=True, critic="mlp", actor_starts=4)).train(progress=False)
    assert any("losses/actor_loss" in r for r in tr.log)
    save_policy(tmp_path / "policy.pt", tr, {"planner": "madp", "seed": 3})
    planner = load_policy(tmp_path / "policy.pt")
    res = evaluate_planner(planner, _env(), np.arange(3), 1, 0, progress=False)
    again = evaluate_planner(LearnedPlanner(tr.agent, "madp", "madp"), _env(), np.arange(3), 1, 0, progress=False)
    assert res["cumulative_mse_mean"] == again["cumulative_mse_mean"], "the loaded policy flies as the trained one"
