"""The planning report: runs grouped over seeds, the room to the floor, and the paper's claims, on numbers
worked out by hand."""
import pytest

from laeutils.planning import evaluation
from laeutils.reporting.planning import planning_claims

REPORTED = {"fig_ex2_1_cumulative_mse": {"MADP": 50.0, "CNN-Attention": 95.04, "CNN": 153.91, "Random": 361.55}}


def _run(planner, name, reward, seed, stage1, tuned, n_uavs=4, spacing=16, episodes=2000):
    return {"run": {"planner": planner, "planner_name": name, "reward": reward, "seed": seed, "n_uavs": n_uavs,
                    "static_spacing": spacing},
            "training": {"train_s": 100.0 + seed, "episodes": episodes},
            "test": {"stage1": {"cumulative_mse_db2": stage1}, "tuned": {"cumulative_mse_db2": tuned}}}


RUNS = {"madp-s0": _run("madp", "MADP", "stage1", 0, 300.0, 50.0), "madp-s1": _run("madp", "MADP", "stage1", 1, 310.0, 52.0),
        "att-s0": _run("cnn_attention", "MADDPG-CNN-Attention", "stage1", 0, 320.0, 53.0),
        "cnn-s0": _run("cnn", "MADDPG-CNN", "stage1", 0, 330.0, 54.0),
        "madp-1uav": _run("madp", "MADP", "stage1", 0, 900.0, 90.0, n_uavs=1),
        "madp-short": _run("madp", "MADP", "stage1", 0, 800.0, 80.0, episodes=1000)}
HEUR = {"quadrants": {k: {"random": {"cumulative_mse_db2": 345.0, "std": 1.0},
                          "greedy": {"cumulative_mse_db2": 320.0, "std": 0.0},
                          "oracle": {"cumulative_mse_db2": 290.0, "std": 0.0}} for k in ("stage1", "tuned")},
        "floor": {"stage1": {"cumulative_mse_db2": 145.0}, "tuned": {"cumulative_mse_db2": 45.0}}}


def test_runs_are_grouped_over_seeds_of_one_configuration():
    g = evaluation.learned_by_planner(RUNS, n_uavs=4, static_spacing=16, episodes=2000)
    # the 1-UAV run and the run of 1000 episodes (another configuration) are left out
    assert set(g) == {("madp", "stage1"), ("cnn_attention", "stage1"), ("cnn", "stage1")}
    assert g[("madp", "stage1")]["runs"] == ["madp-s0", "madp-s1"]
    assert g[("madp", "stage1")]["test"]["stage1"] == [300.0, 310.0]


def test_rows_and_metrics_mean_over_seeds_and_the_room_to_the_floor():
    g = evaluation.learned_by_planner(RUNS, 4, 16, 2000)
    rows = {r["planner"]: r for r in evaluation.comparison_rows(g, HEUR, "quadrants", ["stage1", "tuned"])}
    madp = rows["MADP (trained on stage1)"]
    assert madp["seeds"] == 2 and madp["stage1_db2"] == pytest.approx(305.0)
    assert madp["stage1_std"] == pytest.approx(7.0710678)  # std of (300, 310), ddof 1
    assert madp["stage1_room"] == pytest.approx((345 - 305) / (345 - 145))  # = 0.2
    assert rows["Placement floor (ground truth)"]["tuned_room"] == 1.0
    assert rows["Lawnmower"]["stage1_db2"] is None  # not in the heuristics given: left empty, not NaN
    m = evaluation.planning_metrics(g, HEUR, "quadrants", ["stage1", "tuned"])
    assert m["stage1"]["madp"]["cumulative_mse_db2"] == pytest.approx(305.0)
    assert m["tuned"]["oracle"]["room_captured"] == pytest.approx((345 - 290) / (345 - 45))
    assert m["training"]["madp"]["train_s"] == pytest.approx(100.5)


def test_the_claims_say_holds_only_when_the_numbers_do():
    g = evaluation.learned_by_planner(RUNS, 4, 16, 2000)
    claims = planning_claims(g, HEUR, "quadrants", REPORTED)
    assert claims[0].startswith("- MADP < CNN-Attention < CNN < Random") and "— holds" in claims[0]  # 305 < 320 < 330 < 345
    # reduction vs CNN: (330 − 305) / 330 = 7.58 % < the paper's 67.51 %
    assert "+7.58%" in claims[1] and "does not hold" in claims[1]
    assert "1.13×" in claims[3] and "does not hold" in claims[3]  # 345 / 305 vs the paper's 7.2×
    assert "does not hold" in claims[4]  # MADP 305 is not below the oracle's 290
    assert "below our placement floor" in claims[5]  # the paper's 50.00 < our floor 145
    worse = dict(RUNS, **{"cnn-s0": _run("cnn", "MADDPG-CNN", "stage1", 0, 310.0, 54.0)})
    assert "does not hold" in planning_claims(evaluation.learned_by_planner(worse, 4, 16, 2000), HEUR, "quadrants",
                                                     REPORTED)[0]


def test_every_heuristic_but_random_is_deterministic_so_one_repeat_suffices():
    from laeutils.planning.env import CartographyVecEnv
    from laeutils.planning.planners import evaluate_planner
    from tests.test_env import MeanOfSensed, scenarios

    env = CartographyVecEnv(scenarios(e=2, n_t=4), MeanOfSensed(), n_uavs=2, static_spacing=8, init_positions="quadrants",
                            max_move=2, uav_footprint=3, static_footprint=1, history=2, reward_offset=30.0,
                            norm=(-70.0, 5.0))
    for planner in evaluation.heuristics():
        res = evaluate_planner(planner, env, [0, 1], repeats=2, seed=0, progress=False)
        same = (res["trajectories"][0] == res["trajectories"][1]).all()
        assert same == (planner.slug != "random"), planner.slug


def test_runs_of_picks_one_configuration_with_its_resolved_episodes():
    params = {"planner_training": {"episodes": 2000}, "planner_runs": {
        "a": {"planner": "madp", "reward": "stage1", "seed": 0, "static_spacing": 16, "n_uavs": 4},
        "b": {"planner": "madp", "reward": "stage1", "seed": 0, "static_spacing": 16, "n_uavs": 4, "episodes": 1000},
        "c": {"planner": "madp", "reward": "stage1", "seed": 1, "static_spacing": 16, "n_uavs": 4, "episodes": 2000},
        "d": {"planner": "cnn", "reward": "stage1", "seed": 0, "static_spacing": 16, "n_uavs": 4}}}
    assert evaluation.runs_of(params, "madp", "stage1", 4, 16, 2000) == ["a", "c"]
    assert evaluation.runs_of(params, "madp", "stage1", 4, 16, 1000) == ["b"]
    assert evaluation.runs_of(params, "madp", "stage1", 4, None, 2000) == []


def test_notebook_06s_results_come_back_from_the_cache_as_computed(params, tmp_path):
    """Each heuristic, the oracle, the open loop and the floor through the cache: the second call computes nothing
    and returns the same arrays (the JSON round trip keeps shapes and values)."""
    import numpy as np

    from laeutils.planning.cache import Cache

    rng = np.random.default_rng(0)
    maps = (-80 + 5 * rng.standard_normal((2, 3, params["dataset"]["frames_per_slot"], 64, 64))).astype(np.float32)
    params["planning"].update(repeats=2, n_uavs=1, open_loop_episodes=1, floor_candidate_step=32, floor_refine_sweeps=0)
    args = (params, maps, tmp_path, {"quadrants": "quadrants"}, ["tps"])
    kw = dict(oracle_kinds=["tps"], progress=False, train_maps=maps)
    cache = Cache(tmp_path / "c")
    first = evaluation.evaluate_heuristics(*args, **kw, cache=cache)
    floors = evaluation.placement_floors(params, maps, tmp_path, ["tps"], progress=False, cache=cache)
    again = Cache(tmp_path / "c")
    second = evaluation.evaluate_heuristics(*args, **kw, cache=again)
    floors2 = evaluation.placement_floors(params, maps, tmp_path, ["tps"], progress=False, cache=again)
    assert (again.hits, again.misses) == (cache.misses, 0) and cache.misses == 8  # 4 heuristics, 2 oracles, open loop, floor
    uncached = evaluation.evaluate_heuristics(*args, **kw)
    for key, res in first.items():
        assert res["per_slot_mse"].shape == uncached[key]["per_slot_mse"].shape == (2 if key[2] == "random" else 1, 2, 3)
        np.testing.assert_array_equal(second[key]["per_slot_mse"], res["per_slot_mse"])
        np.testing.assert_array_equal(uncached[key]["per_slot_mse"], res["per_slot_mse"])
        assert second[key]["cumulative_mse_mean"] == res["cumulative_mse_mean"] and second[key]["name"] == res["name"]
    assert second[("quadrants", "tps", "open_loop")]["moves"].shape == (2, 1, 2)
    np.testing.assert_array_equal(floors2["tps"]["per_slot_mse"], floors["tps"]["per_slot_mse"])
    assert evaluation.heuristic_rows(second, floors2) == evaluation.heuristic_rows(first, floors)


def test_the_present_field_oracle_and_the_open_loop_come_from_the_main_start_only(params, tmp_path):
    """The pool evaluates one start per job: its job for a second start computes neither the present-field oracle
    nor the open loop (no stage reads them there), the main start's job both."""
    import numpy as np

    rng = np.random.default_rng(1)
    maps = (-80 + 5 * rng.standard_normal((1, 3, params["dataset"]["frames_per_slot"], 64, 64))).astype(np.float32)
    params["planning"].update(repeats=1, n_uavs=1, open_loop_episodes=1)
    kw = dict(oracle_kinds=["tps"], progress=False, train_maps=maps)
    second = evaluation.evaluate_heuristics(params, maps, tmp_path, {"centre": "centre"}, ["tps"], **kw,
                                            main_start="quadrants")
    assert {s for _, _, s in second} == {"random", "lawnmower", "greedy", "static", "oracle"}
    main = evaluation.evaluate_heuristics(params, maps, tmp_path, {"quadrants": "quadrants"}, ["tps"], **kw)
    assert {s for _, _, s in main} == {"random", "lawnmower", "greedy", "static", "oracle", "present_oracle", "open_loop"}
