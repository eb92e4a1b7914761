"""The distillation study's environment wrapper and replay (run by `make test`)."""
import numpy as np

from laeutils.planning.planners import RandomMoves, evaluate_planner
from laeutils.planning.yardsticks import OpenLoop, PresentFieldOracle
from studies.teacher_distillation.distil import CorrectionEnv, Labelled, correction_of, states_of
from tests.test_env import make_env, scenarios


def _open_loop(n_slots, m):
    rng = np.random.default_rng(3)
    return rng.integers(-2, 3, (n_slots - 1, m, 2))


def test_zero_correction_flies_the_open_loop_and_any_move_is_reachable():
    env = make_env(maps=scenarios(e=2, n_t=4, size=16, seed=1))
    ol = _open_loop(4, 2)
    ref = evaluate_planner(OpenLoop(ol), env, [0, 1], 1, progress=False)["trajectories"][0]
    cenv = CorrectionEnv(make_env(maps=scenarios(e=2, n_t=4, size=16, seed=1)), ol)
    cenv.reset([0, 1])
    while not cenv.done:
        cenv.step(np.zeros(cenv.positions.shape))
    np.testing.assert_array_equal(cenv.trajectory, ref)
    cenv.reset([0, 1])
    for move in ([-2, -2], [2, 2], [0, 1]):  # from any open-loop move, every move within ±max_move (SCALE = 2)
        target = np.broadcast_to(np.array(move), cenv.positions.shape)
        u = correction_of(cenv, target)
        assert np.abs(u).max() <= 1.0
        before = cenv.positions.copy()
        cenv.step(u)
        inside = (before + target >= 0).all(axis=-1) & (before + target < 16).all(axis=-1)
        np.testing.assert_array_equal((cenv.positions - before)[inside], target[inside])


def test_replaying_a_labelled_rollout_gives_its_states_and_the_teacher_labels_its_own_states():
    maps = scenarios(e=2, n_t=4, size=16, seed=2)
    ol = _open_loop(4, 2)
    cenv = CorrectionEnv(make_env(maps=maps), ol)
    lab = Labelled(RandomMoves(), PresentFieldOracle())
    res = evaluate_planner(lab, cenv, [0, 1], 1, seed=5, progress=False)
    moves = np.stack(lab.labels, axis=1)  # [n, n_T − 1, M, 2] cells
    assert moves.shape == (2, 3, 2, 2) and np.abs(moves).max() <= 2
    s = states_of(cenv, [0, 1], res["trajectories"][0], pool_factor=4)
    assert s["o"].shape[:2] == (2 * 3, 2) and s["c"].shape == (6, 2, 2)
    # the teacher flown on its own: its labels are the moves it flew (round 0's free labels)
    own = Labelled(PresentFieldOracle(), PresentFieldOracle())
    flown = evaluate_planner(own, make_env(maps=maps), [0, 1], 1, progress=False)["trajectories"][0]
    np.testing.assert_array_equal(np.stack(own.labels, axis=1), np.diff(flown, axis=1))
