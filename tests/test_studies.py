"""The two studies beyond the paper: RecMAE's compute scaling (laeutils.reconstruction.scaling) and the
training-seed spread (laeutils.reconstruction.seeds). Values worked out by hand."""
import copy

import numpy as np
import pytest
import torch

from laeutils.reconstruction import scaling as S
from laeutils.reconstruction import seeds as SD
from laeutils.reporting import figures
from laeutils.reporting import reconstruction as R


@pytest.mark.parametrize("epochs, fraction, want", [(1, 0.06, 0), (2, 0.06, 1), (16, 0.06, 1), (32, 0.06, 2),
                                                    (64, 0.06, 4), (2000, 0.02, 40)])
def test_warmup_is_a_share_of_the_run_at_least_one_epoch_and_never_all(epochs, fraction, want):
    assert S.warmup_epochs(epochs, fraction) == want


def test_run_params_change_only_width_budget_warmup_and_seed(smoke_params):
    before = copy.deepcopy(smoke_params)
    p = S.run_params(smoke_params, 16, 2)
    assert smoke_params == before  # not mutated
    rm, old = p["recmae"], before["recmae"]
    assert (rm["embed_dim"], rm["epochs"], rm["warmup_epochs"], rm["seed"]) == (16, 2, 1, before["recmae_scaling"]["seed"])
    assert {k: v for k, v in rm.items() if k not in ("embed_dim", "epochs", "warmup_epochs", "seed", "checkpoint_every")} == \
        {k: v for k, v in old.items() if k not in ("embed_dim", "epochs", "warmup_epochs", "seed", "checkpoint_every")}
    assert {k: v for k, v in p.items() if k != "recmae"} == {k: v for k, v in before.items() if k != "recmae"}


def test_an_exact_power_law_is_recovered_with_no_uncertainty():
    e = np.array([4, 8, 16, 32])
    law = S.fit_power_law(e, 10.0 * e ** -0.5)
    assert np.exp(law.log_a) == pytest.approx(10.0) and law.b == pytest.approx(0.5)
    assert np.abs(law.cov).max() < 1e-20
    assert law(100) == pytest.approx(1.0)            # 10 · 100^-0.5
    assert law.crossing(1.0) == pytest.approx(100.0)  # (10 / 1)^(1 / 0.5)
    lo, hi = law.band([2000])[:, 0]
    assert lo == pytest.approx(10 * 2000 ** -0.5) and hi == pytest.approx(10 * 2000 ** -0.5)


def test_a_flat_or_rising_curve_never_crosses_a_lower_level():
    law = S.fit_power_law([4, 8, 16], [2.0, 2.0, 2.0])
    assert law.b == pytest.approx(0.0, abs=1e-12) and law.crossing(1.0) == float("inf")
    assert S.fit_power_law([4, 8], [1.0, 2.0]).crossing(0.5) == float("inf")


def test_the_band_of_a_noisy_fit_covers_the_truth_and_widens_away_from_the_data():
    rng = np.random.default_rng(0)
    e = np.array([4, 8, 16, 32, 64])
    law = S.fit_power_law(e, 5.0 * e ** -0.7 * np.exp(rng.normal(0, 0.05, len(e))))
    lo, hi = law.band([16, 2000])
    assert lo[1] <= 5.0 * 2000 ** -0.7 <= hi[1]
    assert np.log(hi[1] / lo[1]) > np.log(hi[0] / lo[0])  # the extrapolation is less sure than the interpolation
    c_lo, c_hi = law.crossing_band(0.5)
    assert c_lo <= (5.0 / 0.5) ** (1 / 0.7) <= c_hi


def test_a_power_law_refuses_one_point_and_non_positive_errors():
    with pytest.raises(ValueError, match="at least two"):
        S.fit_power_law([4], [1.0])
    with pytest.raises(ValueError, match="must be positive and finite"):
        S.fit_power_law([4, 8], [1.0, 0.0])


def test_fit_table_fits_only_the_budgets_from_fit_from_and_finds_the_crossings():
    rows = [{"embed_dim": 8, "epochs": e, "rho": 0.1, "mse_db2": 10.0 * e ** -0.5} for e in (4, 16, 64)]
    rows.append({"embed_dim": 8, "epochs": 1, "rho": 0.1, "mse_db2": 99.0})  # a warm-up point, not fitted
    table, laws = S.fit_table(rows, 4, 400, {"Kriging": {0.1: 1.0}})
    (row,) = table
    assert row["budgets_fitted"] == 3 and row["b"] == pytest.approx(0.5) and row["b_last"] == pytest.approx(0.5)
    assert row["mse_at_400_db2"] == pytest.approx(0.5)  # 10 / 20
    assert row["epochs_to_Kriging"] == pytest.approx(100.0)
    text = R.render_scaling(rows, table, {"embed_dims": [8], "epochs": [1, 4, 16, 64], "fit_from_epochs": 4,
                                           "extrapolate_to": 400}, {"Kriging": {0.1: 1.0}}, {0.1: 0.39})
    assert "extrapolation" in text and "reaches it within 400 epochs for 1 of 1" in text
    assert "The curve flattens" not in text  # an exact power law does not flatten


def test_metric_levels_read_a_metrics_file():
    m = {"kriging": {"rho_10": {"mse_db2": 0.4}, "rho_3": {"mse_db2": 1.3}}}
    assert S.metric_levels(m, "kriging", [0.1, 0.03]) == {0.1: 0.4, 0.03: 1.3}


def _rows(method, per_seed, rho=0.1):
    return [{"method": method, "training_seed": s, "rho": rho, "mask_seed": k, "mse_db2": v}
            for s, vals in per_seed.items() for k, v in enumerate(vals)]


def test_spread_is_over_the_training_seeds_of_the_mask_seed_means():
    rows = _rows("X", {0: [0.5, 1.5], 1: [2.0, 2.0], 2: [3.0, 3.0]})  # seed means 1, 2, 3
    (s,) = SD.spread(rows)
    assert s["training_seeds"] == 3 and s["mse_db2"] == pytest.approx(2.0)
    assert s["training_seed_std"] == pytest.approx(1.0) and (s["min_db2"], s["max_db2"]) == (1.0, 3.0)
    assert SD.spread(_rows("Y", {0: [4.0]}))[0]["training_seed_std"] == 0.0


def test_the_claim_holds_only_if_every_seed_is_below_and_is_established_at_two_stds():
    spread = SD.spread(_rows("V", {0: [1.0], 1: [2.0], 2: [3.0]}))  # 2 ± 1, worst 3
    baselines = {"near": {0.1: 3.5}, "far": {0.1: 5.0}, "below": {0.1: 2.5}}
    c = {x["baseline"]: x for x in R.training_seed_claims(spread, "V", baselines)}
    assert c["near"]["holds"] and not c["near"]["established"] and c["near"]["margin_in_std"] == pytest.approx(1.5)
    assert c["far"]["holds"] and c["far"]["established"] and c["far"]["margin_in_std"] == pytest.approx(3.0)
    assert not c["below"]["holds"] and not c["below"]["established"]  # seed 2 (3.0) is above 2.5
    text = R.render_training_seeds(spread, list(c.values()), [0, 1, 2])
    assert "holds at 2 and is established at 1" in text


def test_with_seed_copies(smoke_params):
    p = SD.with_seed(smoke_params, "ae", 7)
    assert p["ae"]["seed"] == 7 and smoke_params["ae"]["seed"] == 0


def test_another_training_seed_gives_another_model_and_the_same_seed_the_same(smoke_params, tmp_path):
    p = copy.deepcopy(smoke_params)
    p["ae"].update(epochs=1, warmup_epochs=0)
    maps = np.random.default_rng(0).normal(-80, 6, (8, p["dataset"]["frames_per_slot"], 64, 64)).astype(np.float32)
    a, *_ = SD.train(p, "AE", 1, maps, tmp_path / "a.pt", progress=False)
    b, *_ = SD.train(p, "AE", 1, maps, tmp_path / "b.pt", progress=False)
    c, *_ = SD.train(p, "AE", 2, maps, tmp_path / "c.pt", progress=False)
    wa, wb, wc = (torch.cat([q.flatten() for q in m.parameters()]) for m in (a, b, c))
    assert torch.equal(wa, wb) and not torch.equal(wa, wc)
    assert SD.training_seconds(tmp_path / "a.pt") > 0
    rec = SD.reconstructor(p, "AE", tmp_path / "a.pt")
    assert rec.name == "AE"
    with pytest.raises(ValueError, match="model='GP'"):
        SD.reconstructor(p, "GP", tmp_path / "a.pt")


def test_the_summary_reports_both_studies(tmp_path):
    import json

    from laeutils.reporting import summary

    (tmp_path / "metrics").mkdir()
    (tmp_path / "timings").mkdir()
    (tmp_path / "metrics" / "reconstruction.json").write_text(json.dumps(
        {"kriging": {"rho_10": {"mse_db2": 0.4, "mse_db2_std": 0.01}}}))
    (tmp_path / "studies" / "metrics").mkdir(parents=True)
    (tmp_path / "studies" / "metrics" / "training_seeds.json").write_text(json.dumps({
        "training_seeds": [0, 1, 2], "spread": {"AE": {"rho_10": {"mse_db2": 1.25, "training_seed_std": 0.05}}},
        "claims": [{"holds": True, "established": False}, {"holds": True, "established": True}]}))
    (tmp_path / "studies" / "metrics" / "recmae_scaling.json").write_text(json.dumps({"extrapolate_to": 2000, "fits": {
        "d64_rho_10": {
        "mse_at_2000_db2": 0.5, "band_lo_db2": 0.25, "band_hi_db2": 1.0, "b": 0.5, "epochs_to_Kriging": 12345.0,
        "epochs_to_TPS": None}}}))
    text = summary.headline(tmp_path)
    assert "| AE | 1.250 ± 0.050 |" in text
    assert "holds at 2 and is established (≥ 2 training-seed stds) at 1 of 2" in text
    assert "| d64_rho_10 | 0.500 (0.250 – 1.000) | 0.50 | 12,345 | never |" in text


def test_a_flattening_curve_is_flagged():
    mse = {6: 20.0, 12: 5.0, 24: 1.25, 48: 1.0}  # exponent 2, 2, then log2(1.25) = 0.32
    rows = [{"embed_dim": 8, "epochs": e, "rho": 0.1, "mse_db2": m} for e, m in mse.items()]
    table, _ = S.fit_table(rows, 6, 2000, {"K": {0.1: 0.5}})
    assert table[0]["b_last"] == pytest.approx(np.log2(1.25))
    text = R.render_scaling(rows, table, {"embed_dims": [8], "epochs": list(mse), "fit_from_epochs": 6,
                                           "extrapolate_to": 2000}, {"K": {0.1: 0.5}}, {})
    assert "The curve flattens: for 1 of 1" in text


def test_the_held_out_run_is_compared_with_the_law_at_its_budget():
    rows = [{"embed_dim": 8, "epochs": e, "rho": 0.1, "mse_db2": 10.0 * e ** -0.5} for e in (4, 16, 64)]
    rows += [{"embed_dim": 8, "epochs": e, "rho": 0.05, "mse_db2": 20.0 * e ** -0.5} for e in (4, 16, 64)]
    _, laws = S.fit_table(rows, 4, 400, {})
    held = S.held_out(laws, 8, 100, {0.1: 1.0, 0.05: 3.0})  # the law: 10 / 10 = 1.0 and 20 / 10 = 2.0
    assert [h["rho"] for h in held] == [0.1, 0.05]
    assert held[0]["predicted_db2"] == pytest.approx(1.0) and held[0]["inside_band"]  # an exact fit: a zero-width band
    assert held[1]["predicted_db2"] == pytest.approx(2.0) and not held[1]["inside_band"]
    assert held[1]["measured_over_predicted"] == pytest.approx(1.5)
    sc = {"embed_dims": [8], "epochs": [4, 16, 64], "fit_from_epochs": 4, "extrapolate_to": 400}
    refs = {"Kriging": {0.1: 0.5, 0.05: 0.5}}
    text = R.render_scaling(rows, S.fit_table(rows, 4, 400, refs)[0], sc, refs, {}, held, 8)
    assert "held-out test" in text and "above the band at 1 of 2 ρ" in text
    fig = figures.fig_recmae_scaling(rows, laws, 400, {}, fit_from=16, held=held)
    solid = [ln for ln in fig.axes[0].lines if ln.get_linestyle() == "-"]
    assert solid and min(ln.get_xdata().min() for ln in solid) == pytest.approx(16)  # drawn from fit_from only
    assert any(ln.get_marker() == "*" for ln in fig.axes[0].lines)


def test_the_main_run_is_held_out_only_with_the_studys_recipe_at_an_unrun_budget(smoke_params):
    p = copy.deepcopy(smoke_params)
    p["recmae"].update(embed_dim=32, epochs=5, warmup_epochs=S.warmup_epochs(5, p["recmae_scaling"]["warmup_fraction"]))
    p["recmae_scaling"].update(embed_dims=[16, 32], epochs=[1, 2])
    assert S.same_recipe(p)
    assert not S.same_recipe({**p, "recmae": {**p["recmae"], "warmup_epochs": p["recmae"]["warmup_epochs"] + 1}})
    assert not S.same_recipe({**p, "recmae": {**p["recmae"], "embed_dim": 64}})
    assert not S.same_recipe({**p, "recmae": {**p["recmae"], "epochs": 2, "warmup_epochs": 1}})  # a budget it ran


def test_the_main_run_check_names_the_model_and_the_stage():
    got = [{"rho": 0.1, "mse_db2": 1.0}, {"rho": 0.1, "mse_db2": 1.2}, {"rho": 0.05, "mse_db2": 2.0}]
    assert SD.check_main_run("AE", got, {0.1: 1.1, 0.05: 2.0}) == pytest.approx(0.0)
    with pytest.raises(RuntimeError, match="AE's main run gives 0.1 dB² away.*dvc repro baselines"):
        SD.check_main_run("AE", got, {0.1: 1.2, 0.05: 2.0})
