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


def test_the_committed_labels_seed_a_fresh_cache_and_only_for_the_same_settings(tmp_path):
    """A fresh clone reruns the study from results/distil_labels.npz: round 0's parts (10 episodes each, moves = the
    trajectory's steps), the DAgger rounds and the open-loop moves come back as the files the oracles wrote, the
    yardsticks' scores from the result; a run of other settings gets nothing (None)."""
    import json

    from studies.teacher_distillation.distil import seed_cache

    rng = np.random.default_rng(0)
    traj = rng.integers(0, 64, (12, 4, 2, 2))  # 12 training episodes, 4 slots, 2 UAVs
    labels, result = tmp_path / "distil_labels.npz", tmp_path / "distil.json"
    np.savez(labels, round0_trajectories=traj.astype(np.int8), round0_teacher_cumulative_mse=np.arange(12.0),
             open_loop_moves=np.ones((3, 2, 2), np.int8), seed0_round1_episodes=np.array([5, 2], np.int16),
             seed0_round1_trajectories=traj[:2].astype(np.int8), seed0_round1_moves=np.zeros((2, 3, 2, 2), np.int8))
    settings = {"train_episodes": 12, "test_episodes": 2, "rounds": 1, "round_episodes": 2, "profile": "cpu"}
    result.write_text(json.dumps({"settings": settings, "yardsticks": {"present_oracle": {"cumulative_mse_db2": 1.5}}}))
    cache = tmp_path / "cache"
    cache.mkdir()
    assert seed_cache(cache, labels, result, {**settings, "round_episodes": 3}) is None
    assert seed_cache(cache, labels, result, settings) == 1 + 1 + 2 + 1  # open loop, yardstick, 2 parts, 1 round
    with np.load(cache / "labels_round0_part1.npz") as z:
        np.testing.assert_array_equal(z["episodes"], [6, 7, 8, 9, 10, 11])
        np.testing.assert_array_equal(z["moves"], np.diff(traj[6:], axis=1))
        np.testing.assert_array_equal(z["teacher_cumulative_mse"], np.arange(6.0, 12.0))
    with np.load(cache / "labels_seed0_round1.npz") as z:
        assert z["episodes"].tolist() == [5, 2] and z["trajectories"].dtype == np.int64
    assert json.loads((cache / "yardstick_present_oracle.json").read_text()) == {"cumulative_mse_db2": 1.5}
    assert seed_cache(cache, labels, result, settings) == 0  # what the cache holds is never overwritten
