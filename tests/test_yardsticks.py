"""The ground-truth yardsticks bound what they claim under a deterministic reward (issue 23 item 3)."""
import numpy as np
import pytest

from laeutils.planning.planners import StaticOnly, evaluate_planner
from laeutils.planning.sensors import local_moves
from laeutils.planning.yardsticks import OneStepOracle, placement_floor, room_share
from laeutils.reporting.text import room_text
from tests.test_env import make_env, scenarios


def test_local_moves_stay_first():
    m = local_moves(1)
    assert m[0].tolist() == [0, 0] and len(m) == 9 and len({tuple(x) for x in m}) == 9


def test_the_oracle_never_does_worse_than_staying():
    """Staying is one of the oracle's candidates: with a deterministic reward, at every step its error is at
    most the error all UAVs would have had by staying where they were."""
    env = make_env(maps=scenarios(e=3, n_t=5, size=16, seed=4))
    oracle = OneStepOracle()
    obs, rng = env.reset([0, 1, 2]), np.random.default_rng(0)
    while not env.done:
        before = env.positions.copy()
        stay = env.reconstruction_error(before, np.asarray(env.maps[env.episodes, env.t + 1], np.float64))[0]
        obs, _, _ = env.step(oracle.act(env, obs, rng))
        assert (env.errors[:, env.t] <= stay + 1e-9).all()


@pytest.mark.parametrize("step,radius,sweeps", [(8, 0, 0), (8, 1, 2), (16, 2, 1)])
def test_the_floor_is_at_most_static_uavs_in_every_slot(step, radius, sweeps):
    env = make_env(maps=scenarios(e=3, n_t=4, size=16, seed=5))
    floor = placement_floor(env, [0, 1, 2], step, radius, sweeps, progress=False)
    static = evaluate_planner(StaticOnly(), env, [0, 1, 2], repeats=1, progress=False)["per_slot_mse"][0]
    assert (floor["per_slot_mse"] <= static + 1e-9).all()
    assert floor["refine_radius"] == radius and floor["refine_sweeps"] == sweeps


def test_refinement_never_raises_the_floor():
    env = make_env(maps=scenarios(e=2, n_t=3, size=16, seed=6))
    coarse = placement_floor(env, [0, 1], 8, progress=False)["per_slot_mse"]
    refined = placement_floor(env, [0, 1], 8, 2, 3, progress=False)["per_slot_mse"]
    assert (refined <= coarse + 1e-9).all()
    with pytest.raises(ValueError, match="refine_radius"):
        placement_floor(env, [0], 8, -1, 1, progress=False)


def test_a_share_over_one_says_the_floor_is_not_a_bound():
    assert room_share(10.0, 4.0, 6.0) == pytest.approx(1.5) and room_text(1.5) == "not a bound here"
    assert room_text(room_share(10.0, 8.0, 6.0)) == "50%" and room_text(room_share(5.0, 4.0, 6.0)) == "–"


def test_the_open_loop_yardstick_flies_its_moves_in_every_episode():
    from laeutils.planning.yardsticks import OpenLoop, search_open_loop

    env = make_env(maps=scenarios(e=4, n_t=4, size=16, seed=7))
    moves = search_open_loop(env, [0, 1, 2, 3], progress=False)
    assert moves.shape == (3, 2, 2) and np.abs(moves).max() <= env.max_move
    res = evaluate_planner(OpenLoop(moves), env, [0, 1, 2, 3], repeats=1, progress=False)
    traj = res["trajectories"][0]
    assert (traj == traj[0]).all()  # the same trajectory in every episode
    np.testing.assert_array_equal(np.diff(traj[0], axis=0), moves)  # no clipping here: the moves as searched
    static = evaluate_planner(StaticOnly(), env, [0, 1, 2, 3], repeats=1, progress=False)
    # in slot 1 every UAV starts at its start cell and staying is its first candidate: no worse than Static UAVs
    assert res["per_slot_mse"][0, :, 1].mean() <= static["per_slot_mse"][0, :, 1].mean() + 1e-9
    with pytest.raises(ValueError, match="do not fit"):
        evaluate_planner(OpenLoop(moves[:1]), env, [0], repeats=1, progress=False)


def test_the_present_field_oracle_scores_the_slot_just_sensed():
    """It is the one-step search on slot t's truth: where every slot repeats the same field the two oracles choose
    the same moves; with the slots' fields swapped, the present-field oracle's choice is the next-slot oracle's on
    the swapped maps (brute force: each candidate's error against slot t, not t + 1)."""
    from laeutils.planning.yardsticks import PresentFieldOracle

    maps = scenarios(e=2, n_t=3, size=16, seed=7)
    still = np.repeat(maps[:, :1], 3, axis=1)  # the same field in every slot
    env = make_env(maps=still)
    rng = np.random.default_rng(0)
    for oracle in (OneStepOracle(), PresentFieldOracle()):
        env.reset([0, 1])
        if oracle.slug == "oracle":
            next_moves = oracle.act(env, None, rng)
        else:
            np.testing.assert_array_equal(oracle.act(env, None, rng), next_moves)
    shifted = maps[:, [1, 1, 2]].copy()
    shifted[:, 0] = maps[:, 1]  # slot 0 holds slot 1's field: present(shifted, t=0) = next(maps, t=0)
    env_p, env_n = make_env(maps=shifted), make_env(maps=maps)
    env_p.reset([0, 1]), env_n.reset([0, 1])
    np.testing.assert_array_equal(PresentFieldOracle().act(env_p, None, rng), OneStepOracle().act(env_n, None, rng))
    assert PresentFieldOracle.slug == "present_oracle" and PresentFieldOracle.field_offset == 0


def test_the_oracle_split_divides_the_advantage_over_the_open_loop():
    from laeutils.reporting.takeaways import oracle_split

    yard = {"open_loop": {"cumulative_mse_db2": 130.0}, "oracle": {"cumulative_mse_db2": 110.0},
            "present_oracle": {"cumulative_mse_db2": 115.0}}
    text = oracle_split(yard)  # (130 − 115) / (130 − 110) = 75 %
    assert "20.00 dB² below the open loop" in text and "15.00 dB² below it" in text and "75%" in text
    assert oracle_split({"open_loop": {"cumulative_mse_db2": 1.0}}) is None
    assert "no advantage" in oracle_split({**yard, "oracle": {"cumulative_mse_db2": 131.0}})
