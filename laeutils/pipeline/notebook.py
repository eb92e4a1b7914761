"""Run a notebook with papermill and store the executed copy without what changes from run to run.

    python -m laeutils.pipeline.notebook [papermill's options] IN.ipynb OUT.ipynb     (what every DVC notebook stage runs)

papermill executes the notebook as its own command line would (`papermill --help`: the same options). Then the
executed copy loses the fields that differ between two runs of the same code on the same inputs: papermill's
start and end times and durations (of the notebook and of each cell; a stage's wall time is in
results/timings/<stage>.json), the kernel's per-cell execution timestamps, and the random id papermill gives the
cell it injects the parameters into. Everything else (outputs, parameters, status, versions) stays, so a rerun that
changes no result leaves the executed notebooks as they were in `git status`. papermill writes to a sibling
`.NAME.running.ipynb`; the cleaned copy replaces OUT unless OUT (or its committed copy) shows the same outputs within
float rounding (laeutils.core.io.write_settled: a rebuild on another CPU prints 2.4451 for 2.4452). A failed run's
notebook lands at OUT as papermill left it, its error in its cells.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from laeutils.core.io import write_settled

VOLATILE = ("start_time", "end_time", "duration")  # papermill's timing fields, in the notebook's and each cell's block
INJECTED_ID = "injected-parameters"  # the id of the cell papermill injects the parameters into (a random one before)


def strip_volatile(nb: dict) -> dict:
    """The notebook `nb` (nbformat 4, as a dict) without its volatile fields, in place; -> nb."""
    for key in VOLATILE:
        nb.get("metadata", {}).get("papermill", {}).pop(key, None)
    for cell in nb.get("cells", []):
        meta = cell.get("metadata", {})
        meta.pop("execution", None)
        for key in VOLATILE:
            meta.get("papermill", {}).pop(key, None)
        if INJECTED_ID in meta.get("tags", []):
            cell["id"] = INJECTED_ID
    return nb


def clean(path: str | Path, out: str | Path | None = None) -> bool:
    """Write the executed notebook at `path` without its volatile fields to `out` (default: `path`), serialised as
    nbformat (and so papermill) writes a notebook, validated on the way; kept as it is when it shows the same
    outputs within float rounding (write_settled). -> True when written."""
    import nbformat

    path = Path(path)
    nb = strip_volatile(json.loads(path.read_text(encoding="utf-8")))
    if out is not None and "output_path" in nb.get("metadata", {}).get("papermill", {}):
        nb["metadata"]["papermill"]["output_path"] = str(out)  # the name it was run under, not the sibling's
    return write_settled(out or path, nbformat.writes(nbformat.from_dict(nb)))


def main(argv: list[str] | None = None) -> None:
    from papermill.cli import papermill

    argv = list(sys.argv[1:] if argv is None else argv)
    notebooks = [a for a in argv if a.endswith(".ipynb")]
    if len(notebooks) < 2:
        raise SystemExit(f"python -m laeutils.pipeline.notebook: expected IN.ipynb OUT.ipynb among the arguments, got {argv}")
    out = Path(notebooks[-1])
    running = out.with_name(f".{out.stem}.running.ipynb")
    argv[len(argv) - 1 - argv[::-1].index(notebooks[-1])] = str(running)
    try:
        papermill.main(args=argv, prog_name="python -m laeutils.pipeline.notebook", standalone_mode=False)
    except BaseException:
        if running.exists():
            os.replace(running, out)
        raise
    clean(running, notebooks[-1])
    running.unlink()


if __name__ == "__main__":
    main()
