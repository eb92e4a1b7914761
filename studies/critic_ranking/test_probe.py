"""The fixed-noise probe of a learned planner's state dependence (studies/critic_ranking/probe.py, issue 24)."""
import numpy as np
import pytest
import torch

from laeutils.planning.networks import ENCODERS, Actor
from laeutils.planning.sensors import local_moves
from studies.critic_ranking.probe import (
    candidate_errors,
    critic_values,
    fixed_noise_pretanh,
    move_agreement,
    state_dependence,
)
from tests.test_env import make_env, scenarios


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


# --- does the critic rank one UAV's moves as the truth does? ------------------------------------------------------
def test_move_agreement_by_hand():
    # 3 candidates. State 0: the critic's order is the truth's (the best: candidate 2). State 1: the reverse (it
    # prefers candidate 2, the worst, err 4 against the best 1). State 2: every candidate equally good (tied).
    err = np.array([[3.0, 2.0, 1.0], [1.0, 2.0, 4.0], [5.0, 5.0, 5.0]])
    q = np.array([[0.1, 0.2, 0.3], [0.1, 0.2, 0.3], [0.0, 0.5, 0.0]])
    d = move_agreement(q, err, chosen=np.array([2, 0, 0]))
    assert d["spearman"] == pytest.approx((1.0 - 1.0) / 2) and d["tied_states"] == 1  # the tied state left out
    assert d["top1_share"] == pytest.approx(2 / 3)  # states 0 and 2 (any move is a best move there)
    assert d["regret_critic_db2"] == pytest.approx((0.0 + 3.0 + 0.0) / 3)
    assert d["regret_uniform_db2"] == pytest.approx(((2.0 - 1.0) + (7 / 3 - 1.0) + 0.0) / 3)
    assert d["regret_policy_db2"] == 0.0  # the policy took a best move everywhere
    assert d["policy_is_critic_best_share"] == pytest.approx(1 / 3)  # it agrees with its critic in state 0 only
    assert d["q_spread"] == pytest.approx((0.2 + 0.2 + 0.5) / 3) and d["err_spread_db2"] == pytest.approx(5 / 3)
    assert d["states"] == 3 and d["candidates"] == 3


def test_move_agreement_refuses_mismatched_shapes_and_bad_choices():
    with pytest.raises(ValueError, match=r"must both be \[B states, C candidates\]"):
        move_agreement(np.zeros((2, 3)), np.zeros((2, 4)))
    with pytest.raises(ValueError, match="candidate indices"):
        move_agreement(np.zeros((2, 3)), np.ones((2, 3)), chosen=np.array([0, 3]))


def test_candidate_errors_match_flying_each_move():
    """E_{t+1} of a candidate = the error the env reports after stepping with that move (deterministic reward)."""
    env = make_env(maps=scenarios(e=2, n_t=3, size=16, seed=7))
    env.reset([0, 1])
    moves = np.zeros((2, env.n_uavs, 2), np.int64)
    moves[:, 0] = [1, -1]
    cand = local_moves(env.max_move)
    assert len(cand) == (2 * env.max_move + 1) ** 2 and cand[0].tolist() == [0, 0]
    err = candidate_errors(env, moves, 1, cand)
    assert err.shape == (2, len(cand))
    for c in (0, 3, len(cand) - 1):
        trial = moves.copy()
        trial[:, 1] = cand[c]
        twin = make_env(maps=scenarios(e=2, n_t=3, size=16, seed=7))
        twin.reset([0, 1])
        twin.step(trial / env.max_move)
        np.testing.assert_allclose(err[:, c], twin.errors[:, 1], rtol=1e-12)


def test_critic_values_vary_only_the_chosen_uav():
    """Q_i of the first critic with UAV i's action replaced: the row of the unchanged joint action equals the
    critic's own Q_i(s, a)."""
    from laeutils.planning.maddpg import MADDPG
    from tests.configs import planner_config
    agent = MADDPG(planner_config(width=4, dim=8, hidden=16), obs_shape=(2, 3, 8, 8), state_shape=(2, 4, 8, 8), n_agents=2)
    rng = np.random.default_rng(0)
    s = rng.normal(size=(3, 2, 4, 8, 8)).astype(np.float32)
    a = rng.uniform(-1, 1, (3, 2, 2)).astype(np.float32)
    c = rng.integers(0, 8, (3, 2, 2)).astype(np.float32) if agent.cfg.position_inputs else None
    cand = np.array([[0.0, 0.0], [0.5, -0.5], [1.0, 1.0]], np.float32)
    q = critic_values(agent, s, a, c, 1, np.concatenate([cand, a[:1, 1]]))
    assert q.shape == (3, 4)
    with torch.no_grad():
        own = agent.q_all(agent.critic, torch.from_numpy(s), torch.from_numpy(a),
                           None if c is None else torch.from_numpy(c))[:, 1].numpy()
    assert q[0, 3] == pytest.approx(float(own[0]), abs=1e-5)
    assert np.ptp(q[0]) > 0  # the critic sees the candidate
