"""Shipped checkpoints: the cpu profile's trained reconstructors and planner policies, committed under
`checkpoints/`, so that a fresh clone rewrites every table and figure without retraining.

A training that is about to start from nothing in `<data>/<sub>` (the pipeline's `data/`, or a scratch copy)
first looks for `checkpoints/<sub>`. It adopts that file only if

- its sha256 is the one in `checkpoints/MANIFEST.json` (what was committed is what is read),
- the settings it was trained with equal the active ones (the caller's `mismatch(state)` returns None): the
  training configuration, the model and normalisation, the run, the reward checkpoint's sha256. Floats are
  equal within REL_TOL (relative): the normaliser's mean (dBm) and std (dB) are sums over the dataset, whose
  last float32 digits differ between CPUs (numpy's AVX-512 and AVX2 kernels), and a check for exact equality
  refused every shipped checkpoint on another CPU;

and else says why and trains from scratch. An adopted checkpoint is the finished file the same training
would write, so the stage resumes at its last epoch and goes straight to evaluation.

    counterpart(path)         checkpoints/<sub> for a path <data>/<sub> below a folder named `data`, or None
    adopt(path, mismatch)     copy the shipped counterpart to `path` when it matches (-> True: `path` holds it),
                              else False
    freeze(data, root)        copy data/'s finished checkpoints (and the planning stages' cached results, which
                              laeutils.planning.cache reads where their spec matches) into checkpoints/ and write
                              the manifest
    verified(src)             a shipped file's sha256 is the manifest's
    same(a, b)                settings equal: floats within REL_TOL, containers item by item, the rest exactly

`LAE_SHIPPED=0` turns adoption off (`make repro-scratch` retrains everything).
"""
from __future__ import annotations

import argparse
import math
import os
import reprlib
import shutil
from pathlib import Path
from typing import Callable

import torch

from laeutils.core.checkpoint import DIGEST_KEY, save_checkpoint
from laeutils.core.io import atomic_open, load_json, save_json, sha256_file
from laeutils.core.paths import project_root, rel

FOLDER = "checkpoints"
MANIFEST = "MANIFEST.json"
SWITCH = "LAE_SHIPPED"  # "0": never adopt
PATTERNS = ("recmae/checkpoint.pt", "ae/checkpoint.pt", "recmae_tps/checkpoint.pt", "planning_rec/checkpoint.pt",
            "planners/*/policy.pt", "training_seeds/*.pt",  # notebook 12's extra training seeds
            "recmae_scaling/*.pt",  # notebook 11's runs, one per (width, budget)
            "planning/*.json", "planning_settings/*.json", "ablations/*.json",  # notebooks 06, 09, 10's cached results
            "planners/*/evaluation/*.json")  # each planner run's test evaluation (notebook 07)
# (laeutils.planning.cache: read where their spec matches, not adopted into data/ by a training)
# finished runs shipped without their optimiser state (a finished run never resumes, and nothing keys a result on
# these files' bytes; the main reconstructors' sha256 keys the planning results and the policies, so they ship whole)
LEAN = ("recmae_scaling/*.pt", "training_seeds/*.pt")
# Relative tolerance for float settings. The normaliser of the dataset generated here (AVX2) differs from the
# committed one's (AVX-512) by 1.2e-7 (mean, dBm) and 2.8e-7 (std, dB) relative; a normalised input moves by
# under 1e-4 of a std within 1e-5, far below what training resolves.
REL_TOL = 1e-5


def enabled() -> bool:
    value = os.environ.get(SWITCH, "1")
    if value not in ("0", "1"):
        raise ValueError(f"{SWITCH}={value!r} must be 1 (reuse shipped checkpoints) or 0 (train from scratch)")
    return value == "1"


def counterpart(path: Path, root: Path | None = None) -> Path | None:
    """checkpoints/<sub> for `path` = .../data/<sub> (the innermost folder named `data`), else None."""
    parts = Path(path).parts
    if "data" not in parts:
        return None
    cut = len(parts) - 1 - parts[::-1].index("data")
    sub = Path(*parts[cut + 1:]) if cut + 1 < len(parts) else None
    if sub is None:
        return None
    try:
        root = root or project_root()
    except FileNotFoundError:
        return None
    return root / FOLDER / sub


class ManifestError(ValueError):
    """checkpoints/MANIFEST.json is not a manifest this module wrote."""


def _manifest(root: Path) -> dict:
    """{sub: {"sha256", "bytes"}} of checkpoints/MANIFEST.json ({} when there is none); a malformed one raises
    ManifestError naming the file and what is wrong."""
    f = root / FOLDER / MANIFEST
    if not f.is_file():
        return {}
    shown = f"{FOLDER}/{MANIFEST}"
    try:
        m = load_json(f)
    except ValueError as e:
        raise ManifestError(f"{shown} is not readable ({e}): restore it with `git checkout {shown}`") from None
    if not isinstance(m, dict) or not isinstance(m.get("files"), dict):
        raise ManifestError(f"{shown} has no 'files' object (found {reprlib.repr(m)}): restore it with "
                            f"`git checkout {shown}`")
    for sub, entry in m["files"].items():
        if not (isinstance(entry, dict) and isinstance(entry.get("sha256"), str) and isinstance(entry.get("bytes"), int)):
            raise ManifestError(f"{shown}: the entry of {sub!r} is {reprlib.repr(entry)}, not "
                                "{'sha256': <hex string>, 'bytes': <int>}: restore it with `git checkout " + shown + "`")
    return m["files"]


def listed_but_missing(src: Path) -> bool:
    """The manifest lists `src` (a path under checkpoints/) but the file is not there: say so (-> True)."""
    try:
        root = _root_of(Path(src))
    except ValueError:  # not below a checkpoints/ folder: no manifest lists it
        return False
    sub = Path(src).relative_to(root / FOLDER).as_posix()
    if Path(src).is_file() or sub not in _manifest(root):
        return False
    print(f"shipped {FOLDER}/{sub} is listed in {FOLDER}/{MANIFEST} but missing (restore it with "
          f"`git checkout {FOLDER}`): it will be computed")
    return True


def adopt(path: Path, mismatch: Callable[[dict], str | None], root: Path | None = None) -> bool:
    """Before training into `path`: copy its shipped counterpart there if `path` is missing, the manifest's
    sha256 holds and mismatch(state) is None (state: the shipped file, loaded with weights_only=True).
    Prints what it did and why, and prints the same line when `path` already holds that shipped file (an
    adoption by an earlier run), so that a rerun in the same checkout writes the same notebook as a fresh
    clone. -> whether `path` now holds the shipped file of the active settings."""
    path = Path(path)
    if not enabled():
        return False
    src = counterpart(path, root)
    if path.exists():
        if src is not None and src.is_file() and is_copy(path, root) and not mismatch(_load(src)):
            _say_adopted(path, src)
            return True
        return False
    if src is None or not src.is_file():
        if src is not None:
            listed_but_missing(src)
        return False
    if not verified(src):
        print(f"shipped {rel(src)} is not the committed file (sha256 differs from {FOLDER}/{MANIFEST}): not used")
        return False
    why = mismatch(_load(src))
    if why:
        print(f"shipped {rel(src)} was trained with other settings ({why}): training from scratch")
        return False
    with open(src, "rb") as fin, atomic_open(path, "wb") as fout:
        shutil.copyfileobj(fin, fout)
    _say_adopted(path, src)
    return True


def _load(src: Path) -> dict:
    return torch.load(src, map_location="cpu", weights_only=True)


def _say_adopted(path: Path, src: Path) -> None:
    print(f"{rel(path)} is the shipped {rel(src)} (same settings): no training")


def is_copy(path: Path, root: Path | None = None) -> bool:
    """`path` (below data/) holds exactly its shipped counterpart's committed bytes (adopted, not trained here)."""
    src = counterpart(Path(path), root)
    if src is None or not Path(path).is_file():
        return False
    entry = _manifest(_root_of(src)).get(src.relative_to(_root_of(src) / FOLDER).as_posix())
    return entry is not None and sha256_file(path) == entry["sha256"]


def verified(src: Path) -> bool:
    """A shipped file is the committed one: its sha256 is the one checkpoints/MANIFEST.json records."""
    root = _root_of(Path(src))
    expected = _manifest(root).get(Path(src).relative_to(root / FOLDER).as_posix(), {}).get("sha256")
    return expected is not None and sha256_file(src) == expected


def _root_of(src: Path) -> Path:
    for d in src.parents:
        if d.name == FOLDER:
            return d.parent
    raise ValueError(f"{src} does not lie below a {FOLDER}/ folder")


def finished(state: dict) -> bool:
    """A reconstructor's checkpoint at its last epoch, or a planner policy whose training finished (a cached
    result, written once computed, always is)."""
    if "spec" in state and "result" in state:
        return True
    if state.get("kind") == "maddpg-policy":
        return bool(state.get("finished"))
    if "snapshot_of" in state:  # a long run's weights on the way (reconstruction.scaling.train_long_run): complete as such
        return True
    return state.get("epoch") == state.get("config", {}).get("epochs")


def same(a, b, rel_tol: float = REL_TOL) -> bool:
    """Two settings values are equal: numbers with a float among them within `rel_tol` (relative), dicts and
    lists (or tuples) item by item, anything else (ints, strings, bools, None) exactly."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k], rel_tol) for k in a)
    if isinstance(a, (list, tuple)) and type(a) is type(b):
        return len(a) == len(b) and all(same(x, y, rel_tol) for x, y in zip(a, b))
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (a, b))
    if numbers and (isinstance(a, float) or isinstance(b, float)):
        return math.isclose(a, b, rel_tol=rel_tol, abs_tol=0.0)
    return a == b


def differing(saved: dict, active: dict, what: str) -> list[str]:
    """The keys of two settings dicts whose values differ (`same`), as 'what.key: saved → active'."""
    keys, r = sorted(set(saved) | set(active)), reprlib.Repr()
    r.maxstring = r.maxother = 24
    short = r.repr
    return [f"{what}.{k}: {short(saved.get(k, '—'))} shipped, {short(active.get(k, '—'))} active"
            for k in keys if not same(saved.get(k), active.get(k))]


def reason(diffs: list[str], shown: int = 3) -> str | None:
    """The first `shown` differences joined for a message, or None when there are none."""
    more = f" and {len(diffs) - shown} more" if len(diffs) > shown else ""
    return "; ".join(diffs[:shown]) + more if diffs else None


def _is_lean(sub: Path) -> bool:
    return any(sub.match(p) for p in LEAN)


def _lean_copy(state: dict, dst: Path) -> None:
    """A finished training checkpoint's `state` written to `dst` without its optimiser state, its digest recomputed."""
    save_checkpoint(dst, {k: v for k, v in state.items() if k not in ("optimizer", DIGEST_KEY)})


def freeze(data: Path, root: Path | None = None, prune: bool = False) -> dict:
    """Copy every finished checkpoint of `data` matching PATTERNS into checkpoints/ (those matching LEAN without
    their optimiser state) and write the manifest {sub: {sha256, bytes}}. -> the manifest's files.

    Nothing shipped is lost to a wrong call: a missing `data` folder, or one holding nothing to ship, raises before
    anything is touched. The new files are first written to a staging folder beside checkpoints/, then moved in one
    by one (each move atomic), and only then is the manifest written. A shipped file that `data` does not hold is
    kept and stays in the manifest, unless `prune` (then removed after the new set is in place)."""
    root = root or project_root()
    data, ship = Path(data), root / FOLDER
    if not data.is_dir():
        raise FileNotFoundError(f"--data {rel(data)} is not a folder: nothing frozen, checkpoints/ unchanged")
    todo = []
    for pattern in PATTERNS:
        for src in sorted(data.glob(pattern)):
            state = load_json(src) if src.suffix == ".json" else torch.load(src, map_location="cpu", weights_only=True)
            if finished(state):  # a lean file's state is kept for its copy (read once)
                todo.append((src, state if _is_lean(src.relative_to(data)) else None))
            else:
                print(f"{rel(src)} is not finished: not shipped")
    if not todo:
        raise ValueError(f"--data {rel(data)} holds no finished file matching {', '.join(PATTERNS)}: nothing frozen, "
                         "checkpoints/ unchanged")
    old = _manifest(root)
    staging = root / f".{FOLDER}.staging"
    shutil.rmtree(staging, ignore_errors=True)
    for src, state in todo:  # 1. the new set, beside the old
        dst = staging / src.relative_to(data)
        dst.parent.mkdir(parents=True, exist_ok=True)
        if state is not None:
            _lean_copy(state, dst)
        else:
            shutil.copyfile(src, dst)
    files = {}
    for src, _ in todo:  # 2. moved in, each replace atomic
        sub = src.relative_to(data).as_posix()
        dst = ship / sub
        dst.parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / sub, dst)
        files[sub] = {"sha256": sha256_file(dst), "bytes": dst.stat().st_size}
    shutil.rmtree(staging, ignore_errors=True)
    stale = sorted(sub for pattern in PATTERNS for f in ship.glob(pattern)
                   if (sub := f.relative_to(ship).as_posix()) not in files)
    for sub in stale:  # 3. what data/ no longer holds: kept, or pruned now that the new set is in place
        if prune:
            (ship / sub).unlink()
        else:
            files[sub] = old.get(sub) or {"sha256": sha256_file(ship / sub), "bytes": (ship / sub).stat().st_size}
    if stale:
        print(f"{len(stale)} shipped files are not in {rel(data)}: " + ("removed (--prune)" if prune else
              "kept (--prune removes them)"))
    save_json(ship / MANIFEST, {"about": "trained checkpoints of the pipeline's data/ (python -m laeutils.core.shipped "
                                         "freeze); reused by a training only where its settings match",
                                "files": dict(sorted(files.items()))})
    return files


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.core.shipped", description=__doc__.split("\n\n")[0])
    ap.add_argument("command", choices=["freeze", "list"])
    ap.add_argument("--data", default="data", help="the data folder to freeze (default: data)")
    ap.add_argument("--prune", action="store_true", help="freeze: remove the shipped files that --data does not hold")
    a = ap.parse_args(argv)
    root = project_root()
    files = freeze(root / a.data, root, prune=a.prune) if a.command == "freeze" else _manifest(root)
    total = sum(f["bytes"] for f in files.values())
    for sub, f in files.items():
        print(f"{FOLDER}/{sub}  {f['bytes'] / 1e6:.2f} MB  {f['sha256'][:12]}")
    print(f"{len(files)} files, {total / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
