"""The smoke-profile notebook chain the notebook tests share (fixture `smoke` in conftest.py)."""
from pathlib import Path

import papermill as pm

from laeutils.params import resolve_profile
from laeutils.paths import project_root

ROOT = project_root(Path(__file__).parent)
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
PER_RUN = "07_planner_training"  # run once per entry of planner_runs


class SmokeChain:
    """Runs the notebooks in order into one workspace, each at most once."""

    def __init__(self, workspace: Path):
        self.workspace, self.done = workspace, []

    @property
    def results(self) -> Path:
        return self.workspace / "results"

    def run_through(self, stem: str) -> Path:
        for nb in NOTEBOOKS:
            if nb.stem not in self.done:
                if nb.stem == PER_RUN:  # one training run per entry of planner_runs, as the DVC foreach stage
                    for run in resolve_profile("smoke")["planner_runs"]:
                        run_notebook(nb, self.workspace, out_name=f"{nb.stem}_{run}.ipynb", run=run)
                else:
                    run_notebook(nb, self.workspace)
                self.done.append(nb.stem)
            if nb.stem == stem:
                return self.workspace / nb.name
        raise KeyError(stem)


def run_notebook(nb: Path, workspace: Path, out_name: str | None = None, **parameters):
    pm.execute_notebook(str(nb), str(workspace / (out_name or nb.name)), kernel_name="python3", cwd=str(ROOT),
                        parameters={"profile": "smoke", "out_dir": str(workspace / "results"),
                                    "data_dir": str(workspace / "data"), **parameters},
                        progress_bar=False)
