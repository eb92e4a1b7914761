"""`make verify`: regenerated metrics against committed ones, within stated tolerances."""
import json
import shutil

import pytest

from laeutils.pipeline import verify as V
from tests.smoke import NOTEBOOKS


def test_compare_by_hand():
    committed = {"recmae.json": {"rho_10": {"mse_db2": 1.0, "mse_db2_std": 0.01, "time_s": 2.0}},
                 "dataset.json": {"train": {"mean_dbm": -65.0, "samples": 1000}}}
    regenerated = {"recmae.json": {"rho_10": {"mse_db2": 1.09, "mse_db2_std": 0.04, "time_s": 9.0}},
                   "dataset.json": {"train": {"mean_dbm": -65.0 + 5e-3, "samples": 1000}}}
    rows = {r["metric"]: r for r in V.compare(committed, regenerated)}
    assert rows["recmae.json:rho_10/mse_db2"]["ok"]              # 9 % off: within 1e-3 + 10 % for a learned model
    assert rows["recmae.json:rho_10/mse_db2_std"]["ok"]          # spreads: 0.05 + 50 %
    assert rows["recmae.json:rho_10/time_s"]["tolerance"] == "not compared"
    assert rows["dataset.json:train/mean_dbm"]["ok"]             # deterministic: 5e-3 <= 1e-6 + 1e-4·65
    regenerated["dataset.json"]["train"]["mean_dbm"] = -65.0 + 7e-3  # 7e-3 > 1e-6 + 1e-4·65 = 6.501e-3
    rows = {r["metric"]: r for r in V.compare(committed, regenerated)}
    assert not rows["dataset.json:train/mean_dbm"]["ok"] and rows["dataset.json:train/samples"]["ok"]
    regenerated["recmae.json"]["rho_10"]["mse_db2"] = 1.2
    del regenerated["dataset.json"]["train"]["samples"]
    rows = {r["metric"]: r for r in V.compare(committed, regenerated)}
    assert not rows["recmae.json:rho_10/mse_db2"]["ok"] and rows["dataset.json:train/samples"]["regenerated"] == "missing"


def test_a_timing_that_leaves_or_joins_a_file_is_no_mismatch_a_result_is():
    """Timings are never compared, so one that left a metrics file (issue 43 item 7) or joined it passes; a result
    missing on either side fails, and so does a whole file missing."""
    committed = {"recmae.json": {"rho_10": {"mse_db2": 1.0, "time_s": 2.0}}}
    regenerated = {"recmae.json": {"rho_10": {"mse_db2": 1.0, "time_per_frame_ms": 0.3, "nmse": 0.01}}}
    rows = {r["metric"]: r for r in V.compare(committed, regenerated)}
    assert rows["recmae.json:rho_10/time_s"]["ok"] and rows["recmae.json:rho_10/time_s"]["tolerance"] == "not compared"
    assert rows["recmae.json:rho_10/time_per_frame_ms"]["ok"]
    assert not rows["recmae.json:rho_10/nmse"]["ok"]  # a new result: not in the committed file
    rows = {r["metric"]: r for r in V.compare(committed, {})}
    assert not rows["recmae.json:rho_10/time_s"]["ok"] and not rows["recmae.json:rho_10/mse_db2"]["ok"]


def test_render_fits_100_columns():
    rows = V.compare({"reconstruction.json": {"genie": {"rho_10": {"mse_unobserved_db2": 0.123456789}}}},
                     {"reconstruction.json": {"genie": {"rho_10": {"mse_unobserved_db2": 0.123456789}}}})
    text = V.render(rows)
    assert all(len(line) <= 100 for line in text.splitlines()) and "all within tolerance" in text


def _write(folder, files):
    folder.mkdir(parents=True, exist_ok=True)
    for name, obj in files.items():
        (folder / name).write_text(json.dumps(obj))


def test_cli_exit_codes(tmp_path, capsys):
    _write(tmp_path / "a", {"planning.json": {"tps": {"random": {"cumulative_mse_db2": 30.0}}}})
    _write(tmp_path / "b", {"planning.json": {"tps": {"random": {"cumulative_mse_db2": 30.0}}}})
    assert V.main(["--committed", str(tmp_path / "a"), "--results", str(tmp_path / "b")]) == 0
    _write(tmp_path / "b", {"planning.json": {"tps": {"random": {"cumulative_mse_db2": 31.0}}}})
    assert V.main(["--committed", str(tmp_path / "a"), "--results", str(tmp_path / "b")]) == 1
    assert "FAIL" in capsys.readouterr().out


@pytest.mark.notebook
def test_verify_passes_on_a_smoke_rebuild_and_catches_a_change(smoke, smoke_dvc, tmp_path):
    """The smoke pipeline run twice, each with fresh data (by papermill directly, fixture `smoke`, and by
    `dvc repro` in a copy of the project, `smoke_dvc`), gives metrics within the tolerances (the studies' and
    the per-run planner metrics included); a changed metric is caught."""
    smoke.run_through(NOTEBOOKS[-1].stem)
    shutil.copytree(smoke_dvc.results, tmp_path / "results")
    committed, rebuilt = smoke.results / "metrics", tmp_path / "results" / "metrics"
    assert V.main(["--committed", str(committed), "--results", str(rebuilt)]) == 0
    changed = tmp_path / "changed"
    shutil.copytree(rebuilt, changed)
    d = json.loads((changed / "reconstruction.json").read_text())
    d["kriging"]["rho_10"]["mse_db2"] *= 1.01
    (changed / "reconstruction.json").write_text(json.dumps(d))
    assert V.main(["--committed", str(committed), "--results", str(changed)]) == 1


def test_the_per_run_planner_metrics_are_compared(tmp_path):
    """results/planners/<run>/metrics.json beside results/metrics: a changed test value fails, a timing does not."""
    run = {"run": {"name": "madp-stage1-s0"}, "training": {"train_s": 10.0, "slot_steps_per_s": 40.0},
           "test": {"stage1": {"cumulative_mse_db2": 140.0}}}
    for side in ("a", "b"):
        _write(tmp_path / side / "metrics", {"planning.json": {"tps": {"random": {"cumulative_mse_db2": 30.0}}}})
        _write(tmp_path / side / "planners" / "madp-stage1-s0", {"metrics.json": run})
    args = ["--committed", str(tmp_path / "a" / "metrics"), "--results", str(tmp_path / "b" / "metrics")]
    assert "planners/madp-stage1-s0/metrics.json" in V.load_dir(tmp_path / "a" / "metrics")
    _write(tmp_path / "b" / "planners" / "madp-stage1-s0",
           {"metrics.json": {**run, "training": {"train_s": 99.0, "slot_steps_per_s": 5.0}}})
    assert V.main(args) == 0  # timings and rates are not compared
    _write(tmp_path / "b" / "planners" / "madp-stage1-s0",
           {"metrics.json": {**run, "test": {"stage1": {"cumulative_mse_db2": 200.0}}}})
    assert V.main(args) == 1


def test_the_committed_planner_metrics_are_read_from_git():
    from laeutils.core.paths import project_root

    got = V.load_git("HEAD", "results/metrics", project_root())
    assert "reconstruction.json" in got and any(k.startswith("planners/") for k in got)


def test_table_ii_keeps_its_times_apart_from_the_science(tmp_path):
    """Table II's tables and metrics hold no measured time (they change from run to run); its time column, ours beside
    the paper's, is results/timings/table_II_time (issue 43 item 7)."""
    from types import SimpleNamespace

    from laeutils.reporting.reconstruction import TIMING_KEYS, without_timings, write_table_ii

    def row(method, rho, mse, t):
        return {"method": method, "rho": rho, "n_seeds": 3, "mse_db2": mse, "mse_db2_std": 0.01, "mse_unobserved_db2": mse,
                "rmse_db": mse ** 0.5, "nmse": 0.001, "above_p_max_frac": 0.0, "time_s": t, "time_s_std": 0.1,
                "time_per_frame_ms": t / 3.2, "time_per_frame_ms_std": 0.0}

    summary = [row("Kriging", 0.05, 0.7, 2.5), row("RecMAE", 0.1, 0.8, 0.9), row("Kriging", 0.1, 0.4, 10.0),
               row("RecMAE", 0.05, 1.1, 0.8)]
    methods = [SimpleNamespace(name="RecMAE", slug="recmae"), SimpleNamespace(name="Kriging", slug="kriging")]
    reported = {"table_II_reconstruction": {"rho_0.10": {"Kriging": {"mse": 0.6, "time_s": 10400.0}}}}
    table = write_table_ii(summary, methods, tmp_path, reported)
    assert "time" not in table and "0.800 ± 0.010" in table
    for name in ("table_II.csv", "table_II_reconstruction.csv"):
        header = (tmp_path / "tables" / name).read_text().splitlines()[0]
        assert not any(k in header.split(",") for k in TIMING_KEYS) and "time" not in header, (name, header)
    metrics = json.loads((tmp_path / "metrics" / "reconstruction.json").read_text())
    assert metrics["kriging"]["rho_10"]["mse_db2"] == 0.4 and "time_s" not in metrics["kriging"]["rho_10"]
    times = (tmp_path / "timings" / "table_II_time.md").read_text()
    assert "| Kriging | 10% | 10.00 ± 0.10 | 3.125 | 10400 |" in times  # 10 s / 3.2 per frame; the paper's time
    assert "| RecMAE | 10% | 0.90 ± 0.10 | 0.281 |  |" in times          # the paper gives none here
    assert without_timings([{"time_s": 1.0, "mse_db2": 2.0}]) == [{"mse_db2": 2.0}]
