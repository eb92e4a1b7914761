"""Notebooks 09 and 10: the settings swept one at a time, the ablation sweeps read from planner_runs, the
result cache, the oracle's move lattice, and the tables and claims on numbers worked out by hand."""
import copy

import numpy as np
import pytest

from laeutils.planning import ablations
from laeutils.planning.cache import Cache
from laeutils.planning.yardsticks import OneStepOracle
from laeutils.reporting.planning import ablation_claims, settings_claims

REPORTED = {"fig_ex2_1_cumulative_mse": {"MADP": 50.0, "CNN-Attention": 95.04, "CNN": 153.91, "Random": 361.55},
            "fig_ex2_2_static_spacing": {4: 20.34, 8: 34.10, 16: 50.00, "none": 225.71},
            "fig_ex2_3_uav_count": {4: 50.00, 3: 176.16, 2: 198.65, 1: 495.60}}


def test_settings_vary_one_value_at_a_time_around_the_main_one(params):
    params["planning"].update(init_positions="quadrants", max_move=2, uav_footprint=3)
    params["planning_settings"].update(formations=["centre", "quadrants"], max_moves=[2, 4, 8], uav_footprints=[3, 5])
    s = ablations.settings(params)
    assert list(s) == ["main", "init_positions=centre", "max_move=4", "max_move=8", "uav_footprint=5"]
    assert s["main"]["overrides"] == {} and s["max_move=8"]["overrides"] == {"max_move": 8}


def test_the_ablation_sweeps_are_read_from_planner_runs(params):
    run = {"planner": "madp", "reward": "stage1", "seed": 0}
    params["planner_runs"] = {
        "a": {**run, "static_spacing": None, "n_uavs": 4}, "b": {**run, "static_spacing": 4, "n_uavs": 4},
        "c": {**run, "static_spacing": 16, "n_uavs": 4}, "c1": {**run, "seed": 1, "static_spacing": 16, "n_uavs": 4},
        "d": {**run, "static_spacing": 16, "n_uavs": 1},
        "short": {**run, "static_spacing": 8, "n_uavs": 4, "episodes": 3},   # other episodes: not in the sweep
        "cnn": {**run, "planner": "cnn", "static_spacing": 8, "n_uavs": 4}}  # other planner: not in the sweep
    params["ablations"].update(planner="madp", reward="stage1", episodes=None, spacing_sweep_uavs=4, uav_sweep_spacing=16)
    c = ablations.ablation_configs(params)
    assert c["spacing"] == [(4, 4, ["b"]), (16, 4, ["c", "c1"]), (None, 4, ["a"])]  # denser first, none last
    assert c["uavs"] == [(16, 1, ["d"]), (16, 4, ["c", "c1"])]
    params["ablations"]["episodes"] = 3  # only the short run is left: one configuration is no sweep
    with pytest.raises(ValueError, match="spacing sweep needs planner_runs entries"):
        ablations.ablation_configs(params)


def test_test_subset_takes_the_first_episodes_and_refuses_more_than_there_are():
    maps = np.arange(5)[:, None]
    assert ablations.test_subset(maps, 2).ravel().tolist() == [0, 1]
    assert ablations.test_subset(maps, None) is maps
    with pytest.raises(ValueError, match="test_episodes=6"):
        ablations.test_subset(maps, 6)


def test_the_oracle_tries_every_move_or_an_even_lattice_of_them():
    assert len(OneStepOracle().candidate_moves(2)) == 25
    assert len(OneStepOracle(5).candidate_moves(2)) == 25 and len(OneStepOracle(7).candidate_moves(2)) == 25
    moves = OneStepOracle(5).candidate_moves(8)
    assert sorted(set(moves[:, 0].tolist())) == [-8, -4, 0, 4, 8] and len(moves) == 25
    assert moves[0].tolist() == [0, 0]  # ordered by |d_row| + |d_col|: ties go to the smallest move
    assert (np.diff(np.abs(moves).sum(axis=1)) >= 0).all()
    assert len(OneStepOracle().candidate_moves(8)) == 17 ** 2
    with pytest.raises(ValueError, match="moves_per_axis=1"):
        OneStepOracle(1)


def test_evaluate_goes_through_the_cache_and_a_changed_parameter_recomputes(params, tmp_path):
    rng = np.random.default_rng(0)
    maps = (-80 + 5 * rng.standard_normal((1, 2, params["dataset"]["frames_per_slot"], 64, 64))).astype(np.float32)
    params["planning"].update(repeats=1, n_uavs=1)
    cache = Cache(tmp_path)
    first = ablations.evaluate(params, maps, tmp_path, "tps", "static", cache, progress=False)
    again = ablations.evaluate(params, maps, tmp_path, "tps", "static", cache, progress=False)
    assert again == first and (cache.hits, cache.misses) == (1, 1)
    assert len(first["per_slot_mse_db2"]) == 2 and first["cumulative_mse_db2"] == pytest.approx(sum(first["per_slot_mse_db2"]))
    params["planning"]["static_spacing"] = 8
    denser = ablations.evaluate(params, maps, tmp_path, "tps", "static", cache, progress=False)
    assert cache.misses == 2 and denser["cumulative_mse_db2"] < first["cumulative_mse_db2"]
    floor = ablations.evaluate(params, maps, tmp_path, "tps", "floor", cache, progress=False)
    params["planning"].update(max_move=4)  # the floor places footprints anywhere: the move limit plays no part
    assert ablations.evaluate(params, maps, tmp_path, "tps", "floor", cache, progress=False) == floor
    assert cache.misses == 3
    params["planning"].update(init_positions="corners")  # but the start cells are among its candidates
    ablations.evaluate(params, maps, tmp_path, "tps", "floor", cache, progress=False)
    assert cache.misses == 4
    params["planning"].update(init_positions="quadrants")
    params["planning"].update(max_move=2)
    every = ablations.evaluate(params, maps, tmp_path, "tps", "oracle", cache, progress=False)
    lattice = ablations.evaluate(params, maps, tmp_path, "tps", "oracle", cache, oracle_moves_per_axis=5, progress=False)
    assert lattice == every and cache.misses == 5  # 5 x 5 moves at max_move 2 are every move: one result


def _res(random, greedy, oracle, floor, std=0.0):
    r = lambda v: {"cumulative_mse_db2": v, "std": 0.0}  # noqa: E731
    return {"random": {"cumulative_mse_db2": random, "std": std}, "greedy": r(greedy), "oracle": r(oracle),
            "floor": r(floor)}


def test_settings_rows_give_the_room_and_shares_only_where_there_is_room(params):
    params["planning"].update(init_positions="quadrants", max_move=2, uav_footprint=3)
    params["planning_settings"].update(formations=["quadrants"], max_moves=[2, 8], uav_footprints=[3])
    res = {"main": {"stage1": _res(300.0, 280.0, 250.0, 200.0)},
           "max_move=8": {"stage1": _res(300.0, 299.0, 299.5, 299.0)}}  # room 1 dB² < 2 % of Random
    rows = ablations.settings_rows(params, res)
    main = next(r for r in rows if r["main"] and r["varied"] == "max move (cells)")
    assert main["room_db2"] == 100.0 and main["room_share_of_random"] == pytest.approx(1 / 3)
    assert main["greedy_share"] == pytest.approx(0.2) and main["oracle_share"] == pytest.approx(0.5)
    assert main["random_over_floor"] == pytest.approx(1.5)
    far = next(r for r in rows if r["value"] == 8)
    assert far["oracle_share"] is None and far["greedy_share"] is None
    claims = settings_claims(rows, REPORTED)
    assert "takes 50%–50%" in claims[0] and "reached in no regime (largest 1.50×)" in claims[0]
    assert "no bound where a planner gets below it" not in claims[0]
    res["max_move=8"]["stage1"]["oracle"]["cumulative_mse_db2"] = 290.0  # below the floor's 299
    claims = settings_claims(ablations.settings_rows(params, res), REPORTED)
    assert "no bound where a planner gets below it: max move (cells) 8." in claims[0]


def _row(sweep, value, madp, random, floor, kind="stage1"):
    return {"sweep": sweep, "value": value, "reward_reconstructor": kind, "seeds": 1, "madp_db2": madp, "madp_std": 0.0,
            "random_db2": random, "greedy_db2": random, "static_db2": random, "oracle_db2": random, "floor_db2": floor,
            "madp_room": None, "paper_madp_db2": None}


def test_ablation_claims_check_monotone_trends_and_the_papers_ratios():
    rows = [_row("spacing", "4", 20.0, 30.0, 10.0), _row("spacing", "8", 40.0, 50.0, 20.0),
            _row("spacing", "16", 50.0, 60.0, 30.0), _row("spacing", "none", 230.0, 400.0, 100.0),
            _row("uavs", "1", 600.0, 700.0, 300.0), _row("uavs", "2", 300.0, 310.0, 200.0),
            _row("uavs", "3", 320.0, 300.0, 150.0), _row("uavs", "4", 50.0, 60.0, 30.0)]
    claims = ablation_claims(rows, REPORTED)
    assert "denser static sensors" in claims[0] and "— holds" in claims[0] and "Random: holds" in claims[0]
    assert "more UAVs" in claims[1] and "— does not hold" in claims[1]  # 300 < 320 breaks 1 > 2 > 3 > 4
    # no static sensors vs spacing 16: 230 / 50 = 4.60× vs the paper's 225.71 / 50 = 4.51×: within 20 %
    assert "ours 4.60×" in claims[2] and "(holds within 20 %" in claims[2] and "Random 6.67×" in claims[2]
    # 1 UAV vs 4: 600 / 50 = 12.00× vs 495.60 / 50 = 9.91×: 21 % off
    assert "ours 12.00×" in claims[3] and "does not hold within 20 %" in claims[3]


def test_ablation_rows_put_the_papers_madp_beside_ours_in_the_stage1_rows_only():
    stat = {"cumulative_mse_db2": 1.0, "std": 0.0}
    res = {(None, 4): {k: {"madp": [{"cumulative_mse_db2": 200.0}, {"cumulative_mse_db2": 210.0}],
                           **{s: stat for s in ablations.SLUGS}} for k in ("stage1", "tuned")}}
    rows = ablations.ablation_rows({"spacing": [(None, 4, ["a", "b"])]}, res, REPORTED)
    s1 = next(r for r in rows if r["reward_reconstructor"] == "stage1")
    assert s1["value"] == "none" and s1["paper_madp_db2"] == 225.71 and s1["madp_db2"] == 205.0
    assert s1["madp_std"] == pytest.approx(7.0710678) and s1["seeds"] == 2
    assert next(r for r in rows if r["reward_reconstructor"] == "tuned")["paper_madp_db2"] is None


def test_without_the_oracle_and_the_floor_the_rows_metrics_and_report_leave_them_out(smoke_params):
    """The cpu profile's ablations.yardsticks: Random, Greedy and Static UAVs only (issue 25's budget)."""
    from laeutils.reporting.planning import render_ablations

    params = copy.deepcopy(smoke_params)
    params["ablations"]["yardsticks"] = ["random", "greedy", "static"]
    res = {(None, 4): {"stage1": {"madp": [{"cumulative_mse_db2": 200.0}, {"cumulative_mse_db2": 210.0}],
                                  **{s: {"cumulative_mse_db2": v, "std": 0.0}
                                     for s, v in (("random", 300.0), ("greedy", 250.0), ("static", 280.0))}}},
           (16, 4): {"stage1": {"madp": [{"cumulative_mse_db2": 50.0}],
                                **{s: {"cumulative_mse_db2": 60.0, "std": 0.0} for s in ("random", "greedy", "static")}}}}
    configs = {"spacing": [(16, 4, ["c"]), (None, 4, ["a", "b"])]}
    rows = ablations.ablation_rows(configs, res, REPORTED)
    none = next(r for r in rows if r["value"] == "none")
    assert none["oracle_db2"] is None and none["floor_db2"] is None and none["madp_room"] is None
    assert none["greedy_db2"] == 250.0 and none["madp_db2"] == 205.0
    metrics = ablations.ablation_metrics(rows, params)
    assert set(metrics["spacing"]["none"]["stage1"]) == {"madp", "madp_std", "seeds", "madp_room", "random", "greedy",
                                                        "static"}
    assert metrics["yardsticks"] == ["random", "greedy", "static"]
    text = render_ablations(params, rows, [])
    header = next(line for line in text.splitlines() if line.startswith("| value"))
    assert "Greedy" in header and "oracle" not in header and "floor" not in header and "room" not in header
    assert "the one-step oracle and the placement floor per configuration are the paper profile's" in text


@pytest.mark.parametrize("bad", [["greedy", "static"], ["random", "random"], ["random", "genie"]])
def test_ablation_yardsticks_must_hold_random_once_and_name_known_ones(smoke_params, bad):
    from laeutils.core.params import ParamError, validate

    params = copy.deepcopy(smoke_params)
    params["ablations"]["yardsticks"] = bad
    with pytest.raises(ParamError, match=r"ablations\.yardsticks"):
        validate(params)
