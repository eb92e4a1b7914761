"""Every notebook runs end to end under papermill with the smoke profile, into a temporary results/
and data/ (the project's own folders are never touched), and its metrics are finite and plausible.

The notebooks form a chain (03 trains on 02's dataset, 04 loads 03's checkpoint, ...): the `smoke`
fixture runs the chain up to the notebook a test needs, once per session, so any test can run
alone (`pytest -k 04_baselines` runs 01-04).
"""
import json
import math
import re
from pathlib import Path

import nbformat
import papermill as pm
import pytest

from laeutils.core import params as P
from laeutils.reporting.summary import STUDY_STAGES
from tests.smoke import NOTEBOOKS, run_notebook

EXPECTED = {  # files each notebook must write under results/
    "01_channel_model": ["figures/01_los_and_path_loss.png", "figures/01_shadowing.png",
                         "figures/01_example_power_map.png", "tables/01_channel_constants.csv"],
    "02_dataset": ["figures/02_slot_frames.png", "figures/02_ue_tracks.png", "figures/02_dbm_histogram.png",
                   "tables/02_dataset_summary.md", "metrics/dataset.json"],
    "03_recmae_training": ["timings/03_recmae_size_timing.csv", "tables/03_recmae_training_curve.csv",
                           "tables/03_recmae_eval.md", "figures/03_recmae_training_curve.png",
                           "figures/03_recmae_example.png", "metrics/recmae.json"],
    "04_baselines": ["tables/04_ae_training_curve.csv", "tables/04_kriging_check.csv", "tables/table_II.md",
                     "tables/04_recmae_tps_training_curve.csv", "tables/04_recmae_tps_inference_patch_mask.csv",
                     "figures/04_recmae_tps_training_curve.png",
                     "tables/table_II.tex", "tables/table_II_reconstruction.csv", "tables/table_II_mse_by_rho.csv",
                     "figures/fig_ex1_reconstruction.png", "comparison/reconstruction.md", "metrics/reconstruction.json"],
    "05_planning_reconstructor": ["tables/05_planning_reconstructor.md", "figures/05_planning_rec_training_curve.png",
                                  "figures/05_planning_rec_example.png", "metrics/planning_reconstructor.json"],
    "06_planning": ["tables/06_planning_heuristics.md", "tables/06_planning_per_slot.csv",
                    "figures/06_planning_per_slot_mse.png", "figures/06_planning_trajectory.png",
                    "metrics/planning_heuristics.json"],
    "07_planner_training": [f"planners/{run}/{f}" for run in P.resolve_profile("smoke")["planner_runs"]
                            for f in ("curve.csv", "metrics.json")],
    "08_planning_comparison": ["tables/08_planning_comparison.md", "figures/fig_ex2_1_planning.png",
                               "figures/fig_ex2_trajectories.png", "comparison/planning.md", "metrics/planning.json"],
    "09_planning_settings": ["tables/09_planning_settings.md", "figures/09_planning_settings.png",
                             "studies/comparison/planning_settings.md", "studies/metrics/planning_settings.json"],
    "10_ablations": ["tables/10_ablations.md", "figures/fig_ex2_2_spacing.png", "figures/fig_ex2_3_uav_count.png",
                     "comparison/ablations.md", "metrics/ablations.json"],
    "11_recmae_scaling": ["tables/11_recmae_scaling.csv", "tables/11_recmae_scaling_fit.md", "figures/11_recmae_scaling.png",
                          "studies/comparison/recmae_scaling.md", "studies/metrics/recmae_scaling.json"],
    "12_training_seeds": ["tables/12_training_seeds.md", "tables/12_training_seeds_per_run.csv",
                          "figures/12_training_seeds.png", "studies/comparison/training_seeds.md",
                          "studies/metrics/training_seeds.json"],
}
TIMINGS = {"07_planner_training": [f"07_planner_{run}" for run in P.resolve_profile("smoke")["planner_runs"]]}


def test_every_notebook_is_covered():
    assert [nb.stem for nb in NOTEBOOKS] == sorted(EXPECTED)


def _numbers(obj, where=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, f"{where}/{k}")
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield where, obj


# plausible ranges for the smoke profile's metrics (dB², dBm, seconds), by key name
PLAUSIBLE = {"mse_db2": (0.0, 500.0), "mse_unobserved_db2": (0.0, 500.0), "cumulative_mse_db2": (0.0, 5000.0),
             "min_dbm": (-200.0, -30.0), "max_dbm": (-100.0, -30.0), "mean_dbm": (-120.0, -40.0),
             "above_p_max_frac": (0.0, 1.0), "sensed_fraction": (0.0, 1.0),
             "room_captured": (-100.0, 100.0), "std": (0.0, 1000.0)}


RAW = ("[{", "{'", "[PosixPath", "PosixPath(", '{"')


def raw_outputs(path: Path, stderr: bool = False) -> list[str]:
    """The outputs of an executed notebook a reader should not meet: a result shown as its repr (a list of dicts, a
    dict, PosixPath lists), and with `stderr` anything a cell wrote to stderr. -> 'cell N: start of the output'."""
    import nbformat

    bad = []
    for i, c in enumerate(nbformat.read(path, as_version=4).cells):
        for o in c.get("outputs", []) if c.cell_type == "code" else ():
            text = o.get("data", {}).get("text/plain", "") if "data" in o else ""
            if text.lstrip().startswith(RAW) or (stderr and o.get("output_type") == "stream" and o.get("name") == "stderr"):
                bad.append(f"cell {i}: {(text or o.get('text', ''))[:60]!r}")
    return bad


@pytest.mark.notebook
@pytest.mark.parametrize("nb", NOTEBOOKS, ids=[nb.stem for nb in NOTEBOOKS])
def test_notebook_runs_with_smoke_profile(nb, smoke):
    executed = smoke.run_through(nb.stem)
    if executed.is_file():
        assert not raw_outputs(executed), f"{nb.name} shows raw reprs: {raw_outputs(executed)}"
    missing = [f for f in EXPECTED[nb.stem] if not (smoke.results / f).is_file()]
    assert not missing, f"{nb.name} did not write {missing}"
    for stem in TIMINGS.get(nb.stem, [nb.stem]):
        timings = smoke.results / ("studies/timings" if stem.startswith(STUDY_STAGES) else "timings")
        timing = json.loads((timings / f"{stem}.json").read_text())
        assert timing["profile"] == "smoke" and timing["wall_s"] > 0
    for f in EXPECTED[nb.stem]:
        if f.startswith(("metrics/", "studies/metrics/")):
            for key, v in _numbers(json.loads((smoke.results / f).read_text())):
                assert math.isfinite(v), f"{f}: {key} = {v}"
                lo, hi = PLAUSIBLE.get(key.rsplit("/", 1)[-1], (-math.inf, math.inf))
                assert lo <= v <= hi, f"{f}: {key} = {v} outside the plausible [{lo}, {hi}]"


@pytest.mark.notebook
def test_a_typo_in_a_papermill_parameter_fails_the_notebook(tmp_path):
    with pytest.raises(pm.PapermillExecutionError, match="unknown notebook parameter"):
        run_notebook(NOTEBOOKS[0], tmp_path, profle="cpu")


def test_source_notebooks_have_parameters_cell_no_outputs_and_the_project_kernel():
    import nbformat

    for nb_path in NOTEBOOKS:
        nb = nbformat.read(nb_path, as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert any("parameters" in c.metadata.get("tags", []) for c in code), nb_path.name
        assert all(not c.outputs and c.execution_count is None for c in code), f"{nb_path.name} has outputs"
        assert nb.metadata["kernelspec"]["name"] == "laeutils", nb_path.name
        assert "stage.finish(" in code[-1].source, f"{nb_path.name} does not record its wall time"
        # threads come from runtime.threads_for (LAE_THREADS, else run.threads): a notebook that reads run.threads
        # itself ignores LAE_THREADS, and N such jobs on N cores oversubscribe them (10x slower, measured)
        assert not any('["run"]["threads"]' in c.source for c in code), f"{nb_path.name} reads run.threads itself"


def test_source_notebook_cells_stay_short():
    """A code cell tells one step (issue 42 item 6): its loops and bookkeeping live in laeutils, so no code cell
    runs past 15 lines."""
    import nbformat

    long = [(nb_path.name, i, len(c.source.strip().splitlines())) for nb_path in NOTEBOOKS
            for i, c in enumerate(nbformat.read(nb_path, as_version=4).cells)
            if c.cell_type == "code" and len(c.source.strip().splitlines()) > 15]
    assert not long, f"code cells over 15 lines (notebook, cell, lines): {long}"


@pytest.mark.notebook
def test_table_ii_shows_as_a_table_in_the_executed_notebook(smoke):
    """Notebook 04 displays Table II (and its other tables) as Markdown, not as a Python list of dicts."""
    import nbformat

    executed = nbformat.read(smoke.run_through("04_baselines"), as_version=4)
    shown = [o["data"]["text/markdown"] for c in executed.cells if c.cell_type == "code" for o in c.get("outputs", [])
             if "text/markdown" in o.get("data", {})]
    assert any("| method" in m and "|---" in m.replace(":", "-") for m in shown), shown[:1]
    reprs = [o["data"].get("text/plain", "") for c in executed.cells if c.cell_type == "code" for o in c.get("outputs", [])
             if "data" in o]
    assert not any(r.startswith("[{") for r in reprs), "a table shown as a list of dicts"


# executed copies not regenerated since the notebooks learned to show their results: each with why
NOT_YET_RERUN: dict[str, str] = {}


def test_the_committed_executed_notebooks_show_tables_not_reprs_and_no_stderr():
    """Issue 43 item 2: what `make repro` and `make studies` executed reads as a report."""
    root = Path(__file__).parent.parent / "results" / "notebooks"
    bad = {p.relative_to(root).as_posix(): raw_outputs(p, stderr=True) for p in sorted(root.rglob("*.ipynb"))
           if p.name not in NOT_YET_RERUN}
    assert not {k: v for k, v in bad.items() if v}, {k: v[:2] for k, v in bad.items() if v}


# --- executed copies without run-to-run noise (issue 43 item 7) ------------------------------------------------------
def _volatile(nb: dict) -> list[str]:
    from laeutils.pipeline.notebook import INJECTED_ID, VOLATILE

    found = [f"notebook {k}" for k in VOLATILE if k in nb["metadata"].get("papermill", {})]
    for i, c in enumerate(nb["cells"]):
        found += [f"cell {i} {k}" for k in VOLATILE if k in c["metadata"].get("papermill", {})]
        found += [f"cell {i} execution"] if "execution" in c["metadata"] else []
        found += [f"cell {i} id {c['id']}"] if INJECTED_ID in c["metadata"].get("tags", []) and c["id"] != INJECTED_ID else []
    return found


def test_strip_volatile_drops_the_run_times_and_keeps_everything_else():
    from laeutils.pipeline.notebook import strip_volatile

    nb = {"metadata": {"papermill": {"duration": 3.2, "start_time": "t0", "end_time": "t1", "parameters": {"a": 1},
                                     "version": "2.6.0"}, "kernelspec": {"name": "k"}},
          "cells": [{"id": "ab12cd34", "cell_type": "code", "outputs": [{"text": "x"}],
                     "metadata": {"tags": ["injected-parameters"], "execution": {"iopub.status.busy": "t"},
                                  "papermill": {"duration": 0.1, "start_time": "t", "end_time": "t", "status": "completed",
                                                "exception": False}}},
                    {"id": "c01", "cell_type": "markdown", "metadata": {"papermill": {"status": "completed"}}}]}
    out = strip_volatile(nb)
    assert out["metadata"] == {"papermill": {"parameters": {"a": 1}, "version": "2.6.0"}, "kernelspec": {"name": "k"}}
    assert out["cells"][0] == {"id": "injected-parameters", "cell_type": "code", "outputs": [{"text": "x"}],
                               "metadata": {"tags": ["injected-parameters"],
                                            "papermill": {"status": "completed", "exception": False}}}
    assert out["cells"][1]["id"] == "c01" and not _volatile(out)


def test_the_notebook_runner_is_papermill_and_writes_a_copy_that_a_rerun_leaves_unchanged(tmp_path):
    import subprocess
    import sys

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1", metadata={"tags": ["parameters"]}),
                                         nbformat.v4.new_code_cell("print(x + 1)")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    src = tmp_path / "in.ipynb"
    nbformat.write(nb, src)
    copies = []
    for i in range(2):
        out = tmp_path / f"out{i}.ipynb"
        subprocess.run([sys.executable, "-m", "laeutils.pipeline.notebook", "--log-level", "WARNING", "-k", "python3",
                        "-p", "x", "41", str(src), str(out)], check=True, capture_output=True, timeout=300)
        copies.append(out.read_text().replace(out.name, "OUT"))
    executed = json.loads(copies[0])
    assert "".join(executed["cells"][2]["outputs"][0]["text"]) == "42\n", "the parameter reached the notebook"
    assert executed["metadata"]["papermill"]["parameters"] == {"x": 41} and not _volatile(executed)
    assert copies[0] == copies[1], "two runs of the same notebook differ"


def test_the_committed_executed_notebooks_carry_no_run_times():
    root = Path(__file__).parent.parent / "results" / "notebooks"
    bad = {p.relative_to(root).as_posix(): _volatile(json.loads(p.read_text())) for p in sorted(root.rglob("*.ipynb"))}
    assert not {k: v for k, v in bad.items() if v}, {k: v[:3] for k, v in bad.items() if v}


_RUN_TIME = re.compile(r"in this run|slots in \d+ s|^(?!cache:)\S.*\s\d+(\.\d+)? s$")  # times this run measured, as printed


def _printed(nb: dict):
    for i, c in enumerate(nb["cells"]):
        for o in c.get("outputs", []):
            data = o.get("data", {})
            for text in (o.get("text", ""), data.get("text/plain", ""), data.get("text/markdown", "")):
                yield from ((i, line) for line in "".join(text).splitlines())


def test_the_committed_executed_notebooks_print_no_time_measured_in_their_run():
    """A rerun with the shipped checkpoints rewrites no executed notebook for its timings (issue 43 item 7): a
    training prints the time its checkpoint's epochs took (shipped with it), never this run's; the stages' own
    times are in results/timings/."""
    root = Path(__file__).parent.parent / "results" / "notebooks"
    bad = [(p.name, i, line) for p in sorted(root.rglob("*.ipynb")) for i, line in _printed(json.loads(p.read_text()))
           if _RUN_TIME.search(line)]
    assert bad == [], bad[:5]
