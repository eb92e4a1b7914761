"""Every notebook runs end to end under papermill with the smoke profile, in pipeline order,
into a temporary results/ and data/ (the project's own folders are never touched)."""
from pathlib import Path

import papermill as pm
import pytest

from laeutils.paths import project_root

ROOT = project_root(Path(__file__).parent)
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))

EXPECTED = {  # files each notebook must write under results/
    "01_channel_model": ["figures/01_los_and_path_loss.png", "figures/01_shadowing.png",
                         "figures/01_example_power_map.png", "tables/01_channel_constants.csv"],
    "02_dataset": ["figures/02_slot_frames.png", "figures/02_ue_tracks.png", "figures/02_dbm_histogram.png",
                   "tables/02_dataset_summary.md", "metrics/dataset.json"],
    "03_recmae_training": ["tables/03_recmae_size_timing.csv", "tables/03_recmae_training_curve.csv",
                           "tables/03_recmae_eval.md", "figures/03_recmae_training_curve.png",
                           "figures/03_recmae_example.png", "metrics/recmae.json"],
    "04_baselines": ["tables/04_ae_training_curve.csv", "tables/04_kriging_check.csv", "tables/table_II.md",
                     "tables/table_II.tex", "tables/table_II_reconstruction.csv", "figures/fig_ex1_reconstruction.png",
                     "paper_comparison.md", "metrics/reconstruction.json"],
    "05_planning_reconstructor": ["tables/05_planning_reconstructor.md", "figures/05_planning_rec_training_curve.png",
                                  "figures/05_planning_rec_example.png", "metrics/planning_reconstructor.json"],
    "06_planning": ["tables/06_planning_heuristics.md", "figures/06_planning_per_slot_mse.png",
                    "figures/06_planning_trajectory.png", "metrics/planning.json"],
}


@pytest.fixture(scope="session")
def workspace(tmp_path_factory):
    return tmp_path_factory.mktemp("smoke_pipeline")


def test_every_notebook_is_covered():
    assert [nb.stem for nb in NOTEBOOKS] == sorted(EXPECTED)


@pytest.mark.notebook
@pytest.mark.parametrize("nb", NOTEBOOKS, ids=[nb.stem for nb in NOTEBOOKS])
def test_notebook_runs_with_smoke_profile(nb, workspace):
    results, data = workspace / "results", workspace / "data"
    pm.execute_notebook(str(nb), str(workspace / nb.name), kernel_name="python3", cwd=str(ROOT),
                        parameters={"profile": "smoke", "out_dir": str(results), "data_dir": str(data)},
                        progress_bar=False)
    missing = [f for f in EXPECTED[nb.stem] if not (results / f).is_file()]
    assert not missing, f"{nb.name} did not write {missing}"


def test_source_notebooks_have_parameters_cell_and_no_outputs():
    import nbformat

    for nb_path in NOTEBOOKS:
        nb = nbformat.read(nb_path, as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert any("parameters" in c.metadata.get("tags", []) for c in code), nb_path.name
        assert all(not c.outputs and c.execution_count is None for c in code), f"{nb_path.name} has outputs"
