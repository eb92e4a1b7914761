"""Planning results reused while what they depend on is unchanged: the heuristics and ground-truth yardsticks of
notebooks 06, 09 and 10 (hours of reconstructions from scratch), keyed by everything that determines them.

    spec_for(params, data, maps, kind, what)   what a result depends on: the `planning` section, the reward
                                               reconstructor (its checkpoint's sha256), the maps, the code it runs
    Cache(folder, also, shipped)               results as JSON files named by their spec; `folder` written,
                                               `also` (other stages' caches) and `shipped` (committed) only read
    cache_for(data, name, also)                a stage's cache: data/<name>, the pipeline's copy, the shipped one

The maps enter a spec by their fingerprint (shape, each slot's mean in dBm, each episode's std in dB), compared
within shipped.REL_TOL, not by a digest of their bytes: the dataset generated on another CPU differs in its last
float32 digits (numpy's AVX-512 and AVX2 kernels), and a digest refused every result computed elsewhere. The code
enters as the sha256 of the import closure it runs (`laeutils.core.deps`: each file's syntax tree without docstrings
or comments, as Python 3.11 parses it, so documenting or reflowing code keeps the results, shipped ones included):
a heuristic's or yardstick's result that of `laeutils.planning.evaluation` (planners, yardsticks, environment,
reward reconstructors) and of the stage module that computes it; a saved policy's also the learned planners'
(runs, maddpg, networks); files that compute no result (NOT_COMPUTING: parameter rules, progress bars, writing)
are left out. An edit to the trainer or a new
parameter leaves the yardsticks cached.

Shipped results (`checkpoints/<name>/*.json`, `python -m laeutils.core.shipped freeze`) are read only where their
sha256 is the manifest's; a result read from there is also written to `folder`, so a freeze of data/ keeps it.
`LAE_SHIPPED=0` reads none (`make repro-scratch`).
"""
from __future__ import annotations

import functools
import hashlib
import json
import reprlib
import time
from pathlib import Path

import numpy as np

from laeutils.core import deps, shipped
from laeutils.core.io import UnreadableFileError, load_json, plain, save_json, sha256_file
from laeutils.core.paths import input_dir, pipeline_copy, project_root, rel
from laeutils.planning.rewards import CHECKPOINTS

YARDSTICK_CODE = ("laeutils.planning.evaluation",)  # what a heuristic's or a yardstick's result runs
POLICY_CODE = ("laeutils.planning.runs",)           # what a saved policy's evaluation runs beside it
# files of those closures that validate, name, log or store but compute no result: an edit to them (a new
# parameter's rule, a progress bar) keeps the cached results; the values they check enter the spec itself
NOT_COMPUTING = (*(f"laeutils/core/{m}.py" for m in ("params", "deps", "progress", "shipped", "io", "settled", "checkpoint",
                                                     "paths")),
                 "laeutils/planning/cache.py",
                 *(f"laeutils/core/settings/{m}.py" for m in ("__init__", "fields", "world", "reconstruction", "planning",
                                                                "planners")))


@functools.lru_cache(maxsize=64)
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    return sha256_file(path)


def file_digest(path: Path) -> str:
    st = Path(path).stat()
    return _file_digest(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=16)
def source_digest(what: str, stage_module: str, root: Path | None = None) -> str:
    """sha256 over the code a result of `what` runs: the closure of YARDSTICK_CODE, plus POLICY_CODE's for a saved
    policy ("policy"), plus the file of `stage_module` (the dotted module whose function computes it)."""
    root = Path(root or project_root())
    modules = YARDSTICK_CODE + (POLICY_CODE if what == "policy" else ())
    h = hashlib.sha256(deps.source_digest(modules, root, NOT_COMPUTING).encode())
    h.update(deps.code_of((root / Path(*stage_module.split("."))).with_suffix(".py").read_text()).encode())
    return h.hexdigest()


def maps_fingerprint(maps: np.ndarray) -> dict:
    """maps [E, n_T, T, H, W] dBm -> {"shape", "slot_mean_dbm" [E][n_T], "episode_std_db" [E]} (float64 sums)."""
    maps = np.asarray(maps)
    flat = maps.reshape(*maps.shape[:2], -1)
    return {"shape": list(maps.shape), "slot_mean_dbm": flat.mean(axis=2, dtype=np.float64).tolist(),
            "episode_std_db": flat.reshape(len(maps), -1).std(axis=1, dtype=np.float64).tolist()}


def spec_for(params: dict, data: Path, maps: np.ndarray, kind: str, what: str, stage_module: str, **extra) -> dict:
    """Everything a result depends on: the planning section (less what `what` does not read), the reward
    reconstructor's checkpoint (or the classical reconstructor's parameters), the maps' fingerprint, the code,
    and `extra` (repeats, seed, the oracle's lattice, a policy's digest, ...)."""
    rec = {"file": file_digest(input_dir(Path(data), CHECKPOINTS[kind]) / "checkpoint.pt"),
           "r_patch": params["planning"]["reward_r_patch"], "patch_draws": params["planning"]["reward_patch_draws"],
           "batch_size": params["evaluation"]["batch_size"]} if kind in CHECKPOINTS \
        else {"class": kind, "cell_m": params["grid"]["cell_m"]}
    planning = {k: v for k, v in params["planning"].items() if k not in ("reward_reconstructor", "rewards")}
    if what == "floor":  # footprints placed anywhere from the start cells: the move limit and the repeats play no part
        planning = {k: planning[k] for k in ("n_uavs", "static_spacing", "uav_footprint", "static_footprint",
                                             "init_positions", "floor_candidate_step", "floor_refine_radius",
                                             "floor_refine_sweeps")}
    return {"what": what, "reward": kind, "planning": planning, "reconstructor": rec, "maps": maps_fingerprint(maps),
            "source": source_digest(what, stage_module), **extra}


FINGERPRINT = {"shape", "slot_mean_dbm", "episode_std_db"}  # the keys of maps_fingerprint's dict


def _exact(spec: dict) -> dict:
    """The part of a spec that names its file: every maps fingerprint (the test maps, an open loop's search maps)
    by its shape only, as their statistics differ by CPU in their last digits; the file's spec then decides."""
    return {k: {"shape": v["shape"]} if isinstance(v, dict) and FINGERPRINT <= set(v) else v for k, v in spec.items()}


def _diff_paths(saved, active, where: str = "") -> list[str]:
    """The leaves where two specs differ (`shipped.same`), as 'path: saved → active'."""
    if isinstance(saved, dict) and isinstance(active, dict):
        return [d for k in sorted(set(saved) | set(active), key=str)
                for d in _diff_paths(saved.get(k, "—"), active.get(k, "—"), f"{where}.{k}" if where else str(k))]
    if isinstance(saved, list) and isinstance(active, list) and len(saved) == len(active) and len(saved) > 8:
        bad = [i for i, (a, b) in enumerate(zip(saved, active)) if not shipped.same(a, b)]
        return [f"{where}[{bad[0]}] and {len(bad) - 1} more of {len(saved)}"] if bad else []
    if shipped.same(saved, active):
        return []
    r = reprlib.Repr()
    r.maxstring = r.maxother = 24
    return [f"{where}: {r.repr(saved)} stored, {r.repr(active)} now"]


class Cache:
    """Results as JSON files named by the sha256 of what they depend on. `folder` is written; `also` folders
    (another stage's cache) and `shipped` folders (committed, checked against the manifest) are only read. Each file
    keeps the seconds its result took to compute, so a stage that reuses it can still say what it would take from
    scratch: `computed_s` (this run), `reused_s` (the results reused) and `reused_untimed` (results reused from
    files written before times were kept); `shipped_hits` counts the results read from the shipped folders."""

    def __init__(self, folder: Path, also=(), shipped_folders=()):
        self.folder, self.also = Path(folder), [Path(a) for a in also]
        self.shipped = [Path(s) for s in shipped_folders]
        self.hits = self.misses = self.reused_untimed = self.shipped_hits = 0
        self.computed_s = self.reused_s = 0.0

    @staticmethod
    def key(spec: dict) -> str:
        """sha256 of the spec (io.plain: as its file stores it), every maps fingerprint by its shape only."""
        return hashlib.sha256(json.dumps(_exact(plain(spec)), sort_keys=True).encode()).hexdigest()

    def _stored(self, name: str, want: dict):
        """(stored entry, was it shipped) of the first folder holding a matching file, or (None, False).
        An unreadable file (truncated, not JSON, holding NaN) is recomputed, saying so."""
        for folder, is_shipped in ((self.folder, False), *((a, False) for a in self.also),
                                   *((s, True) for s in self.shipped)):
            f = folder / name
            if not f.is_file():
                if is_shipped:
                    shipped.listed_but_missing(f)
                continue
            if is_shipped and not shipped.verified(f):
                continue
            try:
                stored = load_json(f)
                ok = shipped.same(stored["spec"], want)
            except (UnreadableFileError, KeyError, TypeError) as e:
                print(f"cache: {rel(f)} is unreadable ({type(e).__name__}: {e}): its result will be computed")
                continue
            if ok:
                return stored, is_shipped
        return None, False

    def nearest_shipped(self, spec: dict) -> str | None:
        """Why no shipped result of `spec`'s kind (what, reward) matches it: the fields in which the nearest one
        differs (the fewest differing leaves), or None when none of that kind is shipped."""
        want, best = plain(spec), None
        for folder in self.shipped:
            for f in sorted(folder.glob(f"{spec['what']}-{spec['reward']}-*.json")):
                try:
                    diffs = _diff_paths(load_json(f)["spec"], want)
                except (UnreadableFileError, KeyError, TypeError):
                    continue
                if best is None or len(diffs) < len(best[1]):
                    best = (f, diffs)
        if best is None:
            return None
        return f"nearest shipped {rel(best[0])} differs in " + (shipped.reason(best[1]) or "nothing (its file name?)")

    def get(self, spec: dict, compute) -> dict:
        name = f"{spec['what']}-{spec['reward']}-{self.key(spec)[:20]}.json"
        stored, is_shipped = self._stored(name, plain(spec))
        if stored is not None:
            self.hits += 1
            if "compute_s" in stored:
                self.reused_s += stored["compute_s"]
            else:
                self.reused_untimed += 1
            if is_shipped:
                self.shipped_hits += 1
                save_json(self.folder / name, stored)
            return stored["result"]
        self.misses += 1
        if self.shipped and (why := self.nearest_shipped(spec)):
            print(f"cache: computing {name}: {why}")
        t0 = time.perf_counter()
        result = compute()
        seconds = time.perf_counter() - t0
        self.computed_s += seconds
        save_json(self.folder / name, {"spec": spec, "result": result, "compute_s": round(seconds, 2)})
        return result

    def report(self) -> str:
        """One line: what was reused and computed, and the seconds each took. Where the reused results came from (the
        shipped folders or data/) depends on the runs before, not on the results, so it is not said here
        (`shipped_hits`, in the stage's timing file)."""
        untimed = f" ({self.reused_untimed} of them written before times were kept)" if self.reused_untimed else ""
        return (f"cache: {self.hits} reused{untimed}, {self.reused_s:.0f} s when computed; "
                f"{self.misses} computed in {self.computed_s:.0f} s")


def cache_for(data: Path, name: str, also=()) -> Cache:
    """The cache of a stage: `data/name` (written), read also from the pipeline's `data/name` (a run by hand), from
    the other stages' caches named in `also`, and from the shipped results of all of them (unless LAE_SHIPPED=0)."""
    read = []
    for n in (name, *also):
        own, pipe = pipeline_copy(Path(data), n)
        read += ([own] if n != name else []) + ([pipe] if pipe is not None else [])
    try:
        ship = [project_root() / shipped.FOLDER / n for n in (name, *also)] if shipped.enabled() else []
    except FileNotFoundError:  # outside a project checkout: nothing shipped to read
        ship = []
    return Cache(Path(data) / name, also=read, shipped_folders=ship)
