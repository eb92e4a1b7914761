"""Temporal radio-map dataset: episodes of n_T slots × T_i frames on the crossroad.

On disk (memory-mappable), per split ("train", "test") under `data/dataset/`:
  {split}_maps.npy   float32 [E, n_T, T_i, H, W]  power maps in dBm
  {split}_ue_xy.npy  float32 [E, n_T·T_i, N_max, 2]  UE positions in m (NaN = no such UE)
  {split}.json       sidecar: parameters, per-episode seeds, shapes, sha256 of each .npy
One *sample* is one slot, maps[e, s]: a [T_i, H, W] tensor. Slots stay grouped by episode
because the planning stage steps through an episode's slots in order.

Seeds: episode e of a split uses SeedSequence(dataset.seed, spawn_key=(split code, e)), so
train and test never share a stream and adding episodes never changes existing ones.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from laeutils.core.io import load_json, save_json, save_npy, sha256_file
from laeutils.core.params import grid_shape
from laeutils.core.progress import bar
from laeutils.world.channel import ChannelModel
from laeutils.world.mobility import Crossroad
from laeutils.world.shadowing import GudmundsonField

SPLIT_CODES = {"train": 0, "test": 1}
PARAM_SECTIONS = ("grid", "channel", "mobility", "dataset")


def episode_seed(base_seed: int, split: str, index: int) -> np.random.SeedSequence:
    if split not in SPLIT_CODES:
        raise ValueError(f"split={split!r} must be one of {list(SPLIT_CODES)}")
    if not isinstance(index, (int, np.integer)) or isinstance(index, bool) or index < 0:
        raise ValueError(f"episode index {index!r} must be an integer >= 0")
    return np.random.SeedSequence(entropy=base_seed, spawn_key=(SPLIT_CODES[split], index))


class EpisodeGenerator:
    """Simulates one episode: UE walks, their shadowing fields, and the dBm power maps."""

    def __init__(self, params: dict):
        self.channel = ChannelModel.from_params(params)
        self.road = Crossroad.from_params(params)
        ch, mob, ds = params["channel"], params["mobility"], params["dataset"]
        self.field = GudmundsonField(grid_shape(params), params["grid"]["cell_m"], ch["sigma_nlos_db"],
                                     ch["d_corr_m"], workers=params["run"]["threads"])
        self.n_ues, self.dt = tuple(mob["n_ues"]), mob["frame_interval_s"]
        self.n_slots, self.n_frames_slot = ds["slots_per_episode"], ds["frames_per_slot"]

    def __call__(self, seed: np.random.SeedSequence):
        """maps [n_T, T_i, H, W] float32 dBm, ue_xy [n_T·T_i, N, 2] m, N."""
        rng = np.random.default_rng(seed)
        n = int(rng.integers(self.n_ues[0], self.n_ues[1] + 1))
        n_frames = self.n_slots * self.n_frames_slot
        xy, _ = self.road.simulate(rng, n, n_frames, self.dt)
        shadow = self.field.walk(rng, np.linalg.norm(np.diff(xy, axis=0), axis=-1))
        maps = self.channel.power_map_dbm(xy, shadow).astype(np.float32)
        return maps.reshape(self.n_slots, self.n_frames_slot, *self.channel.shape), xy, n


def generate_split(params: dict, split: str, n_episodes: int | None = None, progress: bool = True):
    """Simulate a split: (maps [E, n_T, T_i, H, W] float32, ue_xy [E, n_T·T_i, N_max, 2] float32, n_ues [E])."""
    ds = params["dataset"]
    n_episodes = n_episodes if n_episodes is not None else ds[f"{split}_episodes"]
    if not isinstance(n_episodes, (int, np.integer)) or isinstance(n_episodes, bool) or n_episodes < 1:
        raise ValueError(f"n_episodes={n_episodes!r} must be an integer >= 1")
    gen = EpisodeGenerator(params)
    h, w = gen.channel.shape
    n_max = params["mobility"]["n_ues"][1]
    maps = np.empty((n_episodes, gen.n_slots, gen.n_frames_slot, h, w), np.float32)
    ue_xy = np.full((n_episodes, gen.n_slots * gen.n_frames_slot, n_max, 2), np.nan, np.float32)
    n_ues = np.empty(n_episodes, np.int64)
    for e in bar(range(n_episodes), desc=f"dataset: {split} episodes", disable=not progress):
        maps[e], xy, n_ues[e] = gen(episode_seed(ds["seed"], split, e))
        ue_xy[e, :, : n_ues[e]] = xy
    return maps, ue_xy, n_ues


def write_split(out_dir: str | Path, params: dict, split: str, progress: bool = True) -> dict:
    """Generate one split and write its .npy files and JSON sidecar atomically; return the sidecar plus
    `generation_time_s` (s). The time stays out of the sidecar, so that the folder's content, and the hash DVC
    keys every downstream stage on, depend only on the parameters."""
    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    maps, ue_xy, n_ues = generate_split(params, split, progress=progress)
    elapsed = time.perf_counter() - t0
    files = {}
    for name, arr in (("maps", maps), ("ue_xy", ue_xy)):
        path = out_dir / f"{split}_{name}.npy"
        files[name] = {"file": path.name, "sha256": save_npy(path, arr), "shape": list(arr.shape), "dtype": str(arr.dtype)}
    meta = {
        "split": split,
        "params": {k: params[k] for k in PARAM_SECTIONS},
        "units": {"maps": "dBm", "ue_xy": "m"},
        "n_episodes": int(len(maps)),
        "n_samples": int(len(maps) * maps.shape[1]),
        "n_ues": n_ues.tolist(),
        "episode_seeds": [[params["dataset"]["seed"], SPLIT_CODES[split], e] for e in range(len(maps))],
        "files": files,
    }
    save_json(out_dir / f"{split}.json", meta)
    return {**meta, "generation_time_s": round(elapsed, 3)}


@dataclass
class Split:
    """A split loaded from disk; maps and ue_xy are read-only memory maps."""

    maps: np.ndarray
    ue_xy: np.ndarray
    meta: dict

    @property
    def slots(self) -> np.ndarray:
        """All samples (slots) as [E·n_T, T_i, H, W] dBm."""
        return self.maps.reshape(-1, *self.maps.shape[2:])

    @property
    def slot_ue_xy(self) -> np.ndarray:
        """UE positions per slot, [E·n_T, T_i, N_max, 2] m (NaN = no such UE), aligned with `slots`."""
        e, s, t = self.maps.shape[:3]
        return self.ue_xy.reshape(e * s, t, *self.ue_xy.shape[2:])


def load_split(data_dir: str | Path, split: str, params: dict | None = None, verify: bool = True,
               mmap: bool = True) -> Split:
    """Load a split written by `write_split`, checked against its sidecar and against what the caller asks for.

    Always: the sidecar's split name, files inside `data_dir`, and each array's shape and dtype. With
    `params`: the generating parameters (grid, channel, mobility, dataset) equal those recorded, so
    another profile's data is never used silently. With verify (the default; ~1 s for the cpu
    training split): the sha256 of every file, so a flipped bit or a copied file is caught."""
    if split not in SPLIT_CODES:
        raise ValueError(f"split={split!r} must be one of {list(SPLIT_CODES)}")
    data_dir = Path(data_dir)
    sidecar = data_dir / f"{split}.json"
    if not sidecar.is_file():
        raise FileNotFoundError(f"{sidecar} not found: run the dataset stage (dvc repro dataset)")
    try:
        meta = load_json(sidecar)
    except ValueError as e:
        raise ValueError(f"{sidecar} is not valid JSON ({e}): regenerate the dataset") from e
    if meta.get("split") != split:
        raise ValueError(f"{sidecar} describes split {meta.get('split')!r}, not {split!r}: the files were mixed up")
    if params is not None:
        want = {k: params[k] for k in PARAM_SECTIONS}
        if meta.get("params") != want:
            diff = sorted(f"{sec}.{k}" for sec in PARAM_SECTIONS
                          for k in set(want[sec]) | set(meta.get("params", {}).get(sec, {}))
                          if want[sec].get(k) != meta.get("params", {}).get(sec, {}).get(k))
            raise ValueError(f"{sidecar} was generated with other parameters ({', '.join(diff) or 'sections differ'}): "
                             "rerun the dataset stage for this profile")
    arrays = {}
    root = data_dir.resolve()
    for name in ("maps", "ue_xy"):
        info = meta.get("files", {}).get(name)
        if info is None:
            raise ValueError(f"{sidecar} lists no {name!r} file")
        path = (data_dir / info["file"])
        if path.resolve().parent != root:
            raise ValueError(f"{sidecar}: file {info['file']!r} lies outside the dataset folder {data_dir}")
        if not path.is_file():
            raise FileNotFoundError(f"{path} not found (listed in {sidecar}): regenerate the dataset")
        if verify and sha256_file(path) != info["sha256"]:
            raise ValueError(f"{path} does not match the sha256 in {sidecar} (corrupt or replaced): regenerate the dataset")
        try:
            arr = np.load(path, mmap_mode="r" if mmap else None, allow_pickle=False)
        except (ValueError, OSError, EOFError) as e:
            raise ValueError(f"{path} is not a readable .npy file (truncated?): {e}") from e
        if list(arr.shape) != info["shape"] or str(arr.dtype) != info["dtype"]:
            raise ValueError(f"{path}: shape {arr.shape} {arr.dtype} differs from the sidecar {info['shape']} {info['dtype']}")
        arrays[name] = arr
    maps = arrays["maps"]
    if maps.ndim != 5 or maps.shape[0] != meta.get("n_episodes"):
        raise ValueError(f"{data_dir / meta['files']['maps']['file']}: shape {maps.shape} is not "
                         f"[E = {meta.get('n_episodes')}, n_T, T, H, W]")
    if params is not None:
        ds = params["dataset"]
        want = [ds[f"{split}_episodes"], ds["slots_per_episode"], ds["frames_per_slot"], *grid_shape(params)]
        if list(maps.shape) != want:
            raise ValueError(f"{split} maps have shape {list(maps.shape)}, the parameters ask for {want}")
    return Split(maps, arrays["ue_xy"], meta)
