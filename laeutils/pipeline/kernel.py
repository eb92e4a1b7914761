"""The Jupyter kernel the pipeline runs its notebooks in: ipykernel without its fd capture.

    python -m laeutils.pipeline.kernel        # install it into this environment (make env does)

ipykernel copies what the kernel process writes to its stderr file descriptor into the executing cell's
output, so under `dvc repro` the progress bars (LAE_PROGRESS=text writes them to the process's stderr)
landed in the executed notebooks as hundreds of stderr outputs. This kernel sets
`IPKernelApp.capture_fd_output = False`: the bars stay on the terminal, the executed notebook keeps what
the cells print and display. Its log level is ERROR: the "Kernel is running over TCP without encryption" warning
(the kernel listens on 127.0.0.1 only) printed once per notebook into the `make repro` log, glued to a progress
bar. JupyterLab keeps the ordinary "Python (laeutils)" kernel (widget bars).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from laeutils.core.io import atomic_write_text
from laeutils.core.paths import rel

NAME = "laeutils-pipeline"


def spec() -> dict:
    return {"argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}",
                     "--IPKernelApp.capture_fd_output=False", "--IPKernelApp.log_level=ERROR"],
            "display_name": "Python (laeutils, pipeline: no fd capture)", "language": "python",
            "metadata": {"debugger": False}}


def install(prefix: str | Path = sys.prefix) -> Path:
    """Write the kernelspec under `prefix`/share/jupyter/kernels/laeutils-pipeline; -> its kernel.json."""
    path = Path(prefix) / "share" / "jupyter" / "kernels" / NAME / "kernel.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(spec(), indent=1) + "\n")
    return path


if __name__ == "__main__":
    print(f"installed the kernel {NAME!r}: {rel(install())}")
