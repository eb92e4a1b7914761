"""The closing "What this shows" of each notebook (laeutils.reporting.takeaways): written from results files,
checked here on hand-made ones whose conclusions are worked out by hand."""
import json
from pathlib import Path

import pytest

from laeutils.reporting.takeaways import TAKEAWAYS, what_this_shows

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("[0-9][0-9]_*.ipynb"))


def _write(root: Path, sub: str, obj) -> None:
    (root / sub).parent.mkdir(parents=True, exist_ok=True)
    (root / sub).write_text(json.dumps(obj))


def test_every_notebook_closes_with_what_it_shows():
    for nb in NOTEBOOKS:
        cells = json.loads(nb.read_text())["cells"]
        code = [c for c in cells if c["cell_type"] == "code"]
        shows = "".join(code[-2]["source"])
        stage = "07_planner_training" if nb.stem.startswith("07") else nb.stem
        assert f'what_this_shows("{stage}"' in shows, f"{nb.name}: its cell before stage.finish is not its takeaways"
        assert stage in TAKEAWAYS


def test_the_table_ii_takeaway_ranks_the_methods_and_counts_where_recmae_beats_kriging(tmp_path):
    def m(v):
        return {"mse_db2": v}
    _write(tmp_path, "metrics/reconstruction.json", {
        "recmae": {"rho_10": m(0.5), "rho_3": m(2.0)}, "kriging": {"rho_10": m(0.6), "rho_3": m(1.5)},
        "tps": {"rho_10": m(0.4), "rho_3": m(1.0)}, "genie": {"rho_10": m(0.01), "rho_3": m(0.01)}})
    text = what_this_shows("04_baselines", tmp_path).splitlines()
    assert text[0] == "- ρ = 10 %: TPS 0.400 < RecMAE 0.500 dB²: the paper's RecMAE ranks 2 of 3 (genie-aided Kriging left out)."
    assert text[1].startswith("- ρ = 3 %: TPS 1.000 < Kriging 1.500 < RecMAE 2.000 dB²: the paper's RecMAE ranks 3 of 3")
    assert "beats Kriging at 1 of 2 sensing ratios" in text[2]


@pytest.mark.parametrize("means, holds", [((10, 20, 30, 40), "holds"), ((10, 30, 20, 40), "does not hold")])
def test_the_planning_takeaway_says_whether_the_papers_order_holds(tmp_path, means, holds):
    keys = ("madp", "cnn_attention", "cnn", "random")
    _write(tmp_path, "metrics/planning.json", {"stage1": {k: {"cumulative_mse_db2": v, "room_captured": 0.25}
                                                          for k, v in zip(keys, means)}})
    text = what_this_shows("08_planning_comparison", tmp_path)
    assert f"the paper's order MADP < CNN-Attention < CNN < Random {holds}." in text
    assert "MADP takes" not in text, "no oracle in the file: no room sentence"


def test_the_settings_takeaway_compares_the_room_with_the_papers_ratio(tmp_path):
    row = {"random": {"cumulative_mse_db2": 150.0}, "floor": {"cumulative_mse_db2": 50.0}, "oracle_share": 0.5}
    _write(tmp_path, "studies/metrics/planning_settings.json", {"main": {"stage1": row}})
    reported = {"fig_ex2_1_cumulative_mse": {"Random": 361.55, "MADP": 50.0}}
    text = what_this_shows("09_planning_settings", tmp_path, reported=reported)
    assert "Random is at most 3.0 times the placement floor" in text and "its MADP, so no setting leaves that room" in text
    assert "7.2 times" in text  # 361.55 / 50


def test_an_unknown_stage_is_refused():
    with pytest.raises(ValueError, match="stage='13_x' has no takeaways"):
        what_this_shows("13_x", ".")


def test_the_long_run_takeaway_says_when_the_refit_crosses_before_the_run_that_did_not(tmp_path):
    def point(rho, measured, kriging, reach):
        return {f"e480_rho_{rho}": {"epochs": 480, "of_epochs": 480, "finished": True, "measured_db2": measured,
                                    "Kriging_db2": kriging, "below_Kriging": measured < kriging,
                                    "refit_epochs_to_Kriging": reach}}
    _write(tmp_path, "studies/metrics/recmae_scaling.json", {
        "extrapolate_to": 2000, "fits": {}, "long_run": {**point(10, 0.7, 0.4, 1000.0), **point(3, 1.4, 1.3, 300.0)}})
    text = what_this_shows("11_recmae_scaling", tmp_path).splitlines()
    assert text[0] == ("- The long run, 480 epochs: 0.700 against Kriging's 0.400 at ρ = 10 %, 1.400 against Kriging's "
                       "1.300 at ρ = 3 % dB²: below Kriging at 0 of 2 sensing ratios.")
    assert text[1] == ("- Refitted with it, the power law reaches Kriging at 1000 / 300 epochs; at ρ = 3 % that is before "
                       "480 epochs, where the run itself is above Kriging: the refit is optimistic, the curve still bends.")


def test_the_two_verdicts_are_decided_from_the_numbers(tmp_path):
    """paper_comparison.md opens with Table II's claim and the observation question, decided from hand-made results:
    RecMAE above Kriging at one ρ -> does not hold; a policy 10 dB² below the open loop with std 2 -> holds (10 > 4)."""
    import json

    from laeutils.reporting.summary import decisions

    (tmp_path / "metrics").mkdir()
    rec = {"recmae": {"rho_10": {"mse_db2": 0.5}, "rho_5": {"mse_db2": 0.9}},
           "kriging": {"rho_10": {"mse_db2": 0.6}, "rho_5": {"mse_db2": 0.8}}}
    plan = {"stage1": {"madp": {"cumulative_mse_db2": 134.0, "std": 3.0},
                       "open_loop": {"cumulative_mse_db2": 135.0, "std": 0.0}}}
    (tmp_path / "metrics" / "reconstruction.json").write_text(json.dumps(rec))
    (tmp_path / "metrics" / "planning.json").write_text(json.dumps(plan))
    study = tmp_path / "distil.json"
    (tmp_path / "timings").mkdir()
    (tmp_path / "timings" / "06_planning.json").write_text(json.dumps({"stage": "06_planning", "profile": "cpu"}))
    study.write_text(json.dumps({"settings": {"profile": "cpu"}, "yardsticks": {"present_oracle": {"cumulative_mse_db2": 120.0}},
                                 "seeds": {"0": {"distilled_db2": 123.0, "finetuned_db2": 140.0},
                                           "1": {"distilled_db2": 125.0, "finetuned_db2": 130.0},
                                           "2": {"distilled_db2": 127.0, "finetuned_db2": 135.0}}}))
    text = decisions(tmp_path, study)
    assert "does not hold at the profile's budget (0.500 vs 0.600, 0.900 vs 0.800 dB²)" in text
    assert "MADP 134.00 ± 3.00 dB² — does not hold" in text  # 1 dB² below, 2 std = 6
    assert "(DAgger): 125.00 ± 2.00 dB² over 3 seeds — holds" in text  # 10 > 2 · 2
    assert "(BC + Q): 135.00 ± 5.00 dB² over 3 seeds — does not hold" in text
    assert "reaches 120.00 dB²" in text and "At " not in text  # no long run in these results
    (tmp_path / "timings" / "06_planning.json").write_text(json.dumps({"stage": "06_planning", "profile": "smoke"}))
    text = decisions(tmp_path, study)
    assert "ran in the `cpu` profile, these results in `smoke`: not compared" in text and "DAgger" not in text
