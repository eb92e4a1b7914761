"""Atomic file writes: a crash never leaves a half-written file behind.

Each writer writes to a temporary file in the target's folder, fsyncs it and then
`os.replace`s it over the target, which is atomic on POSIX file systems. The file gets the
permissions a plain `open` would give (0666 less the umask), and temporary files that a killed
earlier write of the same target left behind are removed. JSON is strict: NaN and ±inf are an error.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import IO, Iterator

import numpy as np

from laeutils.core import settled
from laeutils.core.paths import rel


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "wb") -> Iterator[IO]:
    """Open a temporary sibling of `path` for writing; on success it replaces `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{path.name}.*.tmp"):  # left by a killed write of this target
        with contextlib.suppress(FileNotFoundError):
            stale.unlink()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.chmod(tmp, 0o666 & ~_umask())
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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> None:
    with atomic_open(path, "w") as f:
        f.write(text)


class NonFiniteResultError(ValueError):
    """A result to be written is NaN or infinite."""


def check_finite(obj, where: str = "") -> None:
    """Raise NonFiniteResultError naming the first NaN/inf in nested dicts, lists, numbers or arrays."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            check_finite(v, f"{where}/{k}" if where else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            check_finite(v, f"{where}[{i}]")
    elif isinstance(obj, np.ndarray) and np.issubdtype(obj.dtype, np.number):
        if not np.isfinite(obj).all():
            raise NonFiniteResultError(f"non-finite value in {where or 'array'}: {obj[~np.isfinite(obj)][:3]}")
    elif isinstance(obj, (float, np.floating)) and not math.isfinite(obj):
        raise NonFiniteResultError(f"non-finite value {obj} at {where or 'top level'}")


def save_json(path: str | Path, obj) -> None:
    """Strict JSON: a NaN or ±inf anywhere raises NonFiniteResultError naming its key (nothing is written)."""
    atomic_write_text(path, _strict_json(path, obj))


def _strict_json(path: str | Path, obj) -> str:
    """`obj` as the JSON text of the file `path`; a NaN or ±inf raises NonFiniteResultError naming file and key."""
    try:
        check_finite(obj)
    except NonFiniteResultError as e:
        raise NonFiniteResultError(f"refusing to write {Path(path).name}: {e}") from None
    return json.dumps(obj, indent=2, default=_json_default, allow_nan=False) + "\n"


METRIC_DIGITS = 6  # significant digits of a metrics file: the tightest tolerance `laeutils.pipeline.verify` applies is 1e-4
# relative, and float32 sums differ between CPU families from about the 7th digit, which a metric should not show


def significant(obj, digits: int = METRIC_DIGITS):
    """obj with every float rounded to `digits` significant digits (ints, bools, strings and None as they are)."""
    if isinstance(obj, dict):
        return {k: significant(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [significant(v, digits) for v in obj]
    if isinstance(obj, float) and math.isfinite(obj) and obj != 0.0:
        return float(f"{obj:.{digits}g}")
    if isinstance(obj, np.floating):
        return significant(float(obj), digits)
    if isinstance(obj, np.ndarray):
        return significant(obj.tolist(), digits)
    return obj


def save_metrics(path: str | Path, obj, digits: int = METRIC_DIGITS) -> None:
    """A metrics file (results/metrics/, results/planners/<run>/metrics.json, the studies'): save_json's strict
    JSON with every float at `digits` significant digits, kept as it is when it holds the same result within float
    rounding (write_settled), so that a rebuild on another CPU leaves the file as it was."""
    write_settled(path, _strict_json(path, significant(obj, digits)))


def write_settled(path: str | Path, data: bytes | str, keep: bool | None = None) -> bool:
    """Write a result file atomically unless the file on disk, or else its committed copy, holds the same result
    within float rounding (`laeutils.core.settled.same`); then that copy stays, or comes back. `keep` decides instead
    (True: a copy there is the same result, as a figure's PDF whose PNG was kept; False: write). `LAE_SETTLE=0`
    writes every file as computed. -> True when `data` was written."""
    path = Path(path)
    new = data.encode() if isinstance(data, str) else data
    if keep is not False and os.environ.get("LAE_SETTLE", "1") != "0":
        disk = path.read_bytes() if path.is_file() else None
        if disk is not None and (keep or settled.same(disk, new, path.suffix)):
            return False
        head = settled.committed(path)
        if head is not None and (keep or settled.same(head, new, path.suffix)):
            _put(path, head)
            return False
    _put(path, new)
    return True


def save_text(path: str | Path, text: str) -> None:
    """A result file of text (a comparison in Markdown): written unless it holds the same result (write_settled)."""
    write_settled(path, text)


def _put(path: Path, data: bytes) -> None:
    with atomic_open(path, "wb") as f:
        f.write(data)


class UnreadableFileError(ValueError):
    """A file to be read is not what it should be: not JSON, truncated, or holding a NaN or ±inf."""


def _refuse_constant(name: str):
    raise NonFiniteResultError(f"non-finite value {name}")


def load_json(path: str | Path):
    """Strict JSON, as save_json writes it: a truncated or malformed file, or a NaN or ±inf anywhere, raises
    UnreadableFileError naming the file (a result holding NaN is never returned as a result)."""
    path = Path(path)
    try:
        return json.loads(path.read_text(), parse_constant=_refuse_constant)
    except (json.JSONDecodeError, UnicodeDecodeError, NonFiniteResultError) as e:
        raise UnreadableFileError(f"{rel(path)} is not valid strict JSON ({e}): delete it, or rerun the stage "
                                  "that writes it") from None


def plain(obj):
    """`obj` as it reads back from save_json's file: numpy scalars and arrays as Python numbers and lists, paths
    as strings, tuples as lists. The one normalisation a spec gets before it is compared with a stored one."""
    return json.loads(json.dumps(obj, default=_json_default))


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
