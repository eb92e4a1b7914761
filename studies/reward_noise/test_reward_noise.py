"""The reward-noise study (issue 23): its yardstick, costs and choice rule on scorers whose answers are known."""
import numpy as np
import pytest

from studies.reward_noise import reward_noise as RN
from tests.test_env import make_env


def test_moves_and_trial_positions_by_hand():
    assert len(RN.moves(2)) == 25 and RN.moves(1).tolist()[4] == [0, 0]
    env = make_env()
    trial = RN.trial_positions(env, np.array([[0, 0], [5, 5]]), uav=0)
    assert trial.shape == (25, 2, 2) and (trial[:, 1] == [5, 5]).all()
    assert trial[:, 0].min() == 0 and trial[12, 0].tolist() == [0, 0]  # clipped at the corner; the centre stays


def test_a_deterministic_option_costs_nothing_and_noise_costs_something():
    """Expected errors 0, 1, ..., C-1 over the moves: choosing by them costs 0; choosing by a draw with noise
    far above the signal costs on average about the mean gap; the local signal is the std of 0..C-1."""
    c = 9
    base = np.arange(c, dtype=float)
    rng = np.random.default_rng(0)
    held = [lambda trial, truth: base for _ in range(4)]
    noisy = lambda trial, truth: base + 100 * rng.standard_normal(c)  # noqa: E731
    costs = [RN.study_case(np.zeros((c, 1, 2)), None, held, {"exact": held[0], "noisy": noisy}) for _ in range(200)]
    assert all(k["cost_db2"]["exact"] == 0 for k in costs)
    assert np.mean([k["cost_db2"]["noisy"] for k in costs]) == pytest.approx(4.0, abs=0.5)  # a random move's mean gap
    assert costs[0]["local_signal_db2"] == pytest.approx(np.std(base, ddof=1)) and costs[0]["noise_db2"] == 0
    summary = RN.summarise(costs, {"0/0": [1.0, 3.0]})
    assert summary["global_signal_db2"] == pytest.approx(np.sqrt(2))
    assert RN.choose(summary, ["noisy", "exact"]) == "exact" and RN.choose(summary, ["noisy"]) is None


def test_the_scorer_uses_the_given_reconstructor_and_restores_the_env():
    env = make_env()
    before = env.rec
    truth = env.maps[0, 1]
    trial = RN.trial_positions(env, env.init, uav=0)
    got = RN.scorer(env, before)(trial, truth)
    assert env.rec is before and got.shape == (25,)
    np.testing.assert_allclose(got, env.reconstruction_error(trial, np.repeat(truth[None], 25, 0).astype(float))[0])
