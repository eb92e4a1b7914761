"""Where the project lives, and where a notebook reads and writes.

The root is the nearest folder above the cwd that holds dvc.yaml. Papermill and DVC pass `out_dir`
and `data_dir` explicitly (`results`, `data`); a notebook run by hand with its default parameters
(None) writes to the git-ignored `scratch/results` and `scratch/data` instead, so it never writes
over the DVC-tracked outputs. Its inputs (the dataset, upstream checkpoints) are then read from the
pipeline's `data/` when the scratch folder lacks them (`input_dir`, `seed_from_pipeline`).
"""
from __future__ import annotations

import shutil
from pathlib import Path

SCRATCH = "scratch"


def project_root(start: str | Path | None = None) -> Path:
    """The project root (folder with dvc.yaml), searched upwards from `start` (default: cwd)."""
    here = Path(start or Path.cwd()).resolve()
    for d in (here, *here.parents):
        if (d / "dvc.yaml").is_file():
            return d
    pkg_root = Path(__file__).resolve().parents[2]
    if (pkg_root / "dvc.yaml").is_file():
        return pkg_root
    raise FileNotFoundError(f"no dvc.yaml found in {here.name!r} or its parents: run from inside the project")


def rel(path: str | Path) -> str:
    """`path` relative to the project root when it lies inside it (what notebooks print), else unchanged."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(project_root()))
    except (ValueError, FileNotFoundError):
        return str(p)


def resolve_dirs(out_dir: str | None = None, data_dir: str | None = None) -> tuple[Path, Path]:
    """(results dir, data dir): the given folders, or scratch/results and scratch/data for a run by hand."""
    root = project_root() if out_dir is None or data_dir is None else None
    out = Path(out_dir) if out_dir else root / SCRATCH / "results"
    data = Path(data_dir) if data_dir else root / SCRATCH / "data"
    if root is not None:
        print(f"run by hand: writing to {rel(out)} and {rel(data)} (the pipeline passes out_dir=results, data_dir=data)")
    return out, data


def pipeline_copy(data: Path, name: str, top: str = "data") -> tuple[Path, Path | None]:
    """(data/name, the pipeline's <top>/name if it exists and is another folder, else None)."""
    own = Path(data) / name
    try:
        pipe = project_root() / top / name
    except FileNotFoundError:
        return own, None
    return own, (pipe if pipe.exists() and own.resolve() != pipe.resolve() else None)


def input_dir(data: Path, name: str) -> Path:
    """An upstream stage's folder: `data/name` if it exists, else the pipeline's `data/name` (read only)."""
    own, pipe = pipeline_copy(data, name)
    if own.exists() or pipe is None:
        return own
    print(f"reading {name} from the pipeline's {rel(pipe)} ({rel(own)} does not exist)")
    return pipe


def results_input(results: Path, name: str) -> Path:
    """An upstream notebook's output `results/name` (file or folder), else the pipeline's `results/name`."""
    own, pipe = pipeline_copy(results, name, top="results")
    if own.exists() or pipe is None:
        return own
    print(f"reading {name} from the pipeline's {rel(pipe)} ({rel(own)} does not exist)")
    return pipe


def seed_from_pipeline(data: Path, name: str) -> None:
    """Before a stage trains into `data/name`: copy the pipeline's `data/name` there if only it exists,
    so a run by hand resumes the pipeline's (complete) checkpoint instead of training from scratch."""
    own, pipe = pipeline_copy(data, name)
    if own.exists() or pipe is None:
        return
    shutil.copytree(pipe, own)
    print(f"copied the pipeline's {rel(pipe)} to {rel(own)}: training resumes from it")
