"""Atomic file writes: a crash never leaves a half-written file behind.

Each writer writes to a temporary file in the target's folder, fsyncs it and then
`os.replace`s it over the target, which is atomic on POSIX file systems.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import IO, Iterator

import numpy as np


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "wb") -> Iterator[IO]:
    """Open a temporary sibling of `path` for writing; on success it replaces `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    with atomic_open(path, "w") as f:
        f.write(text)


def save_json(path: str | Path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=_json_default) + "\n")


def load_json(path: str | Path):
    return json.loads(Path(path).read_text())


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def save_npy(path: str | Path, array: np.ndarray) -> str:
    """Write `array` as .npy atomically; return the sha256 of the file's bytes."""
    with atomic_open(path, "wb") as f:
        np.save(f, np.ascontiguousarray(array), allow_pickle=False)
    return sha256_file(path)


def sha256_file(path: str | Path, chunk: int = 1 << 22) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def save_figure(fig, path: str | Path, pdf: bool = False) -> list[Path]:
    """Save a matplotlib figure as PNG (and PDF) atomically, without time stamps; return the paths."""
    path = Path(path).with_suffix(".png")
    written = []
    for suffix, meta in ((".png", {"Software": None}), (".pdf", {"CreationDate": None, "Producer": None}))[: 2 if pdf else 1]:
        target = path.with_suffix(suffix)
        with atomic_open(target, "wb") as f:
            fig.savefig(f, format=suffix[1:], dpi=120, bbox_inches="tight", metadata=meta)
        written.append(target)
    return written


def save_table(df_rows: list[dict], path_stem: str | Path, floatfmt: str = ".3f", latex: bool = False) -> list[Path]:
    """Write rows (list of dicts with the same keys) as CSV and Markdown (and LaTeX) atomically."""
    import csv
    import io as _io

    stem = Path(path_stem)
    cols = list(df_rows[0].keys()) if df_rows else []
    buf = _io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    w.writerows(df_rows)
    atomic_write_text(stem.with_suffix(".csv"), buf.getvalue())

    def fmt(v):
        return format(v, floatfmt) if isinstance(v, float) else str(v)

    md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(fmt(r[c]) for c in cols) + " |" for r in df_rows]
    atomic_write_text(stem.with_suffix(".md"), "\n".join(md) + "\n")
    out = [stem.with_suffix(".csv"), stem.with_suffix(".md")]
    if latex:
        tex = ["\\begin{tabular}{" + "l" * len(cols) + "}", "\\hline", " & ".join(cols) + " \\\\", "\\hline"]
        tex += [" & ".join(fmt(r[c]) for c in cols) + " \\\\" for r in df_rows]
        tex += ["\\hline", "\\end{tabular}"]
        atomic_write_text(stem.with_suffix(".tex"), "\n".join(tex) + "\n")
        out.append(stem.with_suffix(".tex"))
    return out
