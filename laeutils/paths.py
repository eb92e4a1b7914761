"""Where the project lives: the root is the nearest folder above the cwd that holds dvc.yaml."""
from __future__ import annotations

from pathlib import Path


def project_root(start: str | Path | None = None) -> Path:
    """The project root (folder with dvc.yaml), searched upwards from `start` (default: cwd)."""
    here = Path(start or Path.cwd()).resolve()
    for d in (here, *here.parents):
        if (d / "dvc.yaml").is_file():
            return d
    pkg_root = Path(__file__).resolve().parent.parent
    if (pkg_root / "dvc.yaml").is_file():
        return pkg_root
    raise FileNotFoundError(f"no dvc.yaml found in {here} or its parents: run from inside the project")


def resolve_dirs(out_dir: str | None = None, data_dir: str | None = None) -> tuple[Path, Path]:
    """(results dir, data dir): the given folders, or the project's `results/` and `data/`."""
    root = project_root() if out_dir is None or data_dir is None else None
    out = Path(out_dir) if out_dir else root / "results"
    data = Path(data_dir) if data_dir else root / "data"
    return out, data
