"""The leave-one-out table of the trainer's changes (studies/planner_recipe/recipe.py), on a hand-made file."""
import pytest

from studies.planner_recipe.recipe import CHANGES, leave_one_out_rows, render_leave_one_out


def _run(mse, sat=0.01, move_std=1.0):
    return {"test_cumulative_mse_db2": mse, "test_move_std_across_episodes": move_std,
            "final_diagnostics": {"diagnostics/saturated_share": sat}}


RUNS = {
    "madp/recipe/episodes_1000/s0": _run(130.0), "madp/recipe/episodes_1000/s1": _run(134.0),
    "madp/without_twin_critics/episodes_1000/s0": _run(150.0, sat=0.5, move_std=0.0),
    "madp/without_twin_critics/episodes_1000/s1": _run(154.0, sat=0.3, move_std=0.2),
    "madp/without_policy_delay/episodes_1000/s0": _run(131.0), "madp/without_policy_delay/episodes_1000/s1": _run(135.0),
    "madp/recipe/bc_weight=0.1/episodes_1000/s0": _run(140.0), "madp/recipe/gamma=0.5/episodes_1000/s0": _run(133.0),
    "madp/recipe/episodes_2000/s0": _run(1.0), "cnn/recipe/episodes_1000/s0": _run(2.0), "heuristics": {},
}


def test_each_row_is_a_variant_with_its_delta_against_the_recipe():
    rows = {r["variant"]: r for r in leave_one_out_rows(RUNS, "madp", 1000)}
    assert list(rows)[0] == "recipe" and set(rows) == {"recipe", "without_twin_critics", "without_policy_delay",
                                                       "recipe/bc_weight=0.1", "recipe/gamma=0.5"}  # not other planners, budgets
    # by hand: the recipe 132 ± 2.83 (std of 130, 134, ddof 1); without twin critics 152 ± 2.83, Δ +20 > 2 · 2.83
    assert rows["recipe"]["mean_db2"] == 132.0 and rows["recipe"]["std_db2"] == pytest.approx(8 ** 0.5)
    t = rows["without_twin_critics"]
    assert t["delta_db2"] == pytest.approx(20.0) and t["exceeds_2_std"] is True
    assert t["saturated_share"] == pytest.approx(0.4) and t["move_std_cells"] == pytest.approx(0.1)
    delay = rows["without_policy_delay"]
    assert delay["delta_db2"] == pytest.approx(1.0) and delay["exceeds_2_std"] is False
    one = rows["recipe/bc_weight=0.1"]  # one seed: no std, no test
    assert one["std_db2"] is None and one["exceeds_2_std"] is None and one["delta_db2"] == pytest.approx(8.0)
    assert rows["recipe"]["exceeds_2_std"] is None


def test_the_report_names_each_change_and_what_its_run_did_instead():
    out = {"reward": "stage1", "profile": "cpu", "setting": {"n_uavs": 4}, "test_episodes": 10,
           "heuristics": {"random": 172.0, "oracle": 114.0}, "runs": RUNS}
    text = render_leave_one_out(out, "madp", 1000)
    what, instead = CHANGES["twin_critics"]
    assert f"| without {what}: {instead} | 2 | 152.00 ± 2.83 | +20.00 | yes |" in text
    assert "| the recipe (every change) | 2 | 132.00 ± 2.83 | – | – |" in text
    assert "Random 172.00, the one-step oracle 114.00." in text
    eta = "| the recipe (every change), with Diffusion-QL's denoising loss on replayed actions, η = 0.1 (`bc_weight=0.1`) | 1 |"
    assert eta in text and "| the recipe (every change), `gamma=0.5` | 1 | 133.00 |" in text


def test_a_file_without_the_recipe_at_that_budget_is_refused():
    with pytest.raises(ValueError, match=r"no run of 'madp' with the recipe at 500 episodes.*variants found \[\]"):
        leave_one_out_rows(RUNS, "madp", 500)
