"""Why does `make repro-scratch` not give the shipped checkpoints bit for bit? RecMAE's first training epoch, with
the code of each commit and each kernel family, against the shipped checkpoint's history.

    .venv/bin/python -m studies.retrain_reproducibility.first_epoch [--refs 01c8553 HEAD] [--isa native avx2]

For each commit (a git worktree of it) and each kernel set (`native`, or `benchmarks/fresh_repro.ISA_LIMITS`),
a child process imports that commit's laeutils, trains Table II's RecMAE (cpu profile, one thread, no shipped
checkpoint) for its first epoch on this checkout's `data/dataset` (the same input for every run) and reports
the epoch's training loss. Beside them, the loss that `checkpoints/recmae/checkpoint.pt` records for its own first
epoch. Writes `results/first_epoch.json`. About 30 s a run; needs `data/dataset` (`make repro` writes it).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import torch

from laeutils.core import io
from laeutils.core.device import cpu_record
from laeutils.core.paths import project_root
from studies.cross_family_qemu.compare import isa_limits

CHILD = """
import json, os, sys, tempfile
root, data = sys.argv[1], sys.argv[2]
sys.path.insert(0, root)
sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()]  # this commit's laeutils
import numpy as np, torch
torch.set_num_threads(1)
try:
    from laeutils.core.params import load
except ImportError:  # before the layers became folders
    from laeutils.params import load
from laeutils.world import dataset as D
from laeutils.reconstruction.recmae_fit import train_recmae
params = load(os.path.join(root, "params.yaml"), profile="cpu")
slots = np.asarray(D.load_split(data, "train", params).slots)
ck = os.path.join(tempfile.mkdtemp(), "checkpoint.pt")
_, _, history = train_recmae(params, slots, ck, progress=False, stop_after_epochs=1)
print(json.dumps({"loss": history[0]["loss"]}))
"""


def kernels(name: str) -> dict:
    """The environment of a kernel set: {} natively, else fresh_repro's ISA_LIMITS[name]."""
    if name == "native":
        return {}
    limits = isa_limits()
    if name not in limits:
        raise ValueError(f"--isa {name!r}: expected native or one of {sorted(limits)}")
    return limits[name]


def first_epoch_loss(ref: str, isa: str, data: Path) -> float:
    """RecMAE's first-epoch training loss with laeutils at `ref`, under the kernel set `isa`."""
    root = project_root()
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(tree), ref], cwd=root, check=True)
        try:
            env = {**os.environ, "LAE_SHIPPED": "0", "OMP_NUM_THREADS": "1", **kernels(isa)}
            res = subprocess.run([sys.executable, "-c", CHILD, str(tree), str(data)], env=env, cwd=tmp,
                                 capture_output=True, text=True)
            if res.returncode:
                raise RuntimeError(f"the first epoch at {ref} ({isa}) failed:\n{res.stderr[-2000:]}")
            return json.loads(res.stdout.strip().splitlines()[-1])["loss"]
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=root, check=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--refs", nargs="+", default=["01c8553", "HEAD"], help="commits whose laeutils trains")
    ap.add_argument("--isa", nargs="+", default=["native", "avx2"], help="kernel sets: native, avx2")
    ap.add_argument("--out", type=Path,
                    default=project_root() / "studies" / "retrain_reproducibility" / "results" / "first_epoch.json")
    a = ap.parse_args(argv)
    root = project_root()
    data = root / "data" / "dataset"
    if not (data / "train_maps.npy").is_file():
        raise SystemExit(f"{data.relative_to(root)} has no train split: run `make repro` (or its dataset stage) first")
    shipped = torch.load(root / "checkpoints" / "recmae" / "checkpoint.pt", map_location="cpu", weights_only=False)
    out = {"what": "RecMAE's first-epoch training loss (cpu profile, one thread) per commit and kernel set, on this "
                   "checkout's dataset, beside the shipped checkpoint's first epoch", "cpu": cpu_record(),
           "shipped_loss": shipped["history"][0]["loss"], "runs": []}
    for ref in a.refs:
        commit = subprocess.run(["git", "rev-parse", "--short", ref], cwd=root, capture_output=True, text=True,
                                check=True).stdout.strip()
        for isa in a.isa:
            loss = first_epoch_loss(commit, isa, data)
            out["runs"].append({"commit": commit, "isa": isa, "loss": loss, "equals_shipped": loss == out["shipped_loss"]})
            print(f"{commit} {isa}: {loss!r} ({'equals' if loss == out['shipped_loss'] else 'differs from'} the "
                  f"shipped {out['shipped_loss']!r})")
    io.save_json(a.out, out)


if __name__ == "__main__":
    main()
