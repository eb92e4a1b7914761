"""Progress bars stay out of the notebooks the pipeline executes (the pipeline's kernel has no fd capture)."""
import json
import sys
from pathlib import Path

import nbformat
import papermill as pm
import pytest
from jupyter_client.kernelspec import KernelSpecManager

from laeutils.pipeline import kernel

CELL = ("import os\nos.environ['LAE_PROGRESS'] = 'text'\nfrom laeutils.core.progress import bar\n"
        "for _ in bar(range(3), desc='counted slots', mininterval=0):\n    pass\n"
        "import sys, time\nsys.__stderr__.flush()\ntime.sleep(1.0)\nprint('done')")


def _run(tmp_path, kernel_name):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(CELL)])
    src, out = tmp_path / "in.ipynb", tmp_path / f"out_{kernel_name}.ipynb"
    nbformat.write(nb, src)
    pm.execute_notebook(str(src), str(out), kernel_name=kernel_name, progress_bar=False)
    return json.dumps(json.loads(out.read_text())["cells"][0]["outputs"])


@pytest.mark.notebook
def test_the_pipeline_kernel_keeps_progress_bars_out_of_the_notebook(tmp_path, monkeypatch):
    """As `dvc repro` runs it: ipykernel turns its fd capture off by itself under pytest, so the kernels here
    start without pytest's marker in their environment. The spec is installed under a temporary prefix that
    JUPYTER_PATH puts first: the environment's own spec (which the pipeline uses, maybe from another checkout
    sharing this environment) is left as it is."""
    monkeypatch.delenv("PYTEST_CURRENT_TEST", raising=False)
    installed = kernel.install(tmp_path / "prefix")
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "prefix" / "share" / "jupyter"))
    assert json.loads(installed.read_text())["argv"][0] == sys.executable
    assert Path(KernelSpecManager().find_kernel_specs()[kernel.NAME]).is_relative_to(tmp_path)  # ours is found
    text = _run(tmp_path, kernel.NAME)
    assert "done" in text and "counted slots" not in text
    # the check can fail: under the default kernel the bar's text lands in the notebook
    assert "counted slots" in _run(tmp_path, "python3")


def test_the_kernelspec_turns_the_capture_off():
    assert "--IPKernelApp.capture_fd_output=False" in kernel.spec()["argv"]


def test_a_stage_log_is_one_bar_per_line_without_kernel_warnings(tmp_path):
    """A DVC notebook stage's command (dvc.yaml's `nb`, here on notebook 02 in the smoke profile): after splitting
    on carriage returns and newlines no line is over 200 characters (no bar glued to another), and the kernel
    prints no TCP warning."""
    import re
    import subprocess

    import yaml

    root = Path(__file__).parent.parent
    nb_cmd = yaml.safe_load((root / "dvc.yaml").read_text())["vars"][0]["nb"]
    assert "laeutils.pipeline.notebook" in nb_cmd and "-k laeutils-pipeline" in nb_cmd
    env = {**__import__("os").environ, "LAE_PROGRESS": "text"}
    cmd = [sys.executable, "-m", "laeutils.pipeline.notebook", "--progress-bar", "--log-level", "WARNING",
           "-k", "laeutils-pipeline",
           "-p", "out_dir", str(tmp_path / "results"), "-p", "data_dir", str(tmp_path / "data"), "-p", "profile", "smoke",
           str(root / "notebooks" / "02_dataset.ipynb"), str(tmp_path / "02.ipynb")]
    res = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    lines = re.split(r"[\r\n]", res.stdout + res.stderr)
    assert max(map(len, lines)) <= 200, max(lines, key=len)[:300]
    assert not [ln for ln in lines if "without encryption" in ln]  # the kernel's TCP warning (issue 43 item 4)
    # Not asserted: "[IPKernelApp] ERROR | KeyboardInterrupt caught in kernel." appeared once mid-notebook in the
    # fresh-clone suite of the twenty-second session (the run still exited 0; the kernel has a session of its own,
    # so no signal to the suite's process group reaches it; the cause is not established)
    assert any("dataset: train episodes" in ln for ln in lines)  # the bars are there, one per line
    # papermill ran into a sibling, which the cleaned copy replaced under the name it was asked for
    assert not list(tmp_path.glob(".*.running.ipynb"))
    meta = __import__("json").loads((tmp_path / "02.ipynb").read_text())["metadata"]["papermill"]
    assert meta["output_path"] == str(tmp_path / "02.ipynb") and "start_time" not in meta
