"""Checkpoints as files: a dict of tensors and plain values saved atomically with a sha256 digest of its contents,
and loaded with weights_only=True and verified (a corrupt, truncated or foreign file raises CheckpointError, naming
it). Shared by the reconstructors' trainer (laeutils.reconstruction.training), the planners' (laeutils.planning
.trainer) and the shipped set (laeutils.core.shipped)."""
from __future__ import annotations

import hashlib
import warnings
from pathlib import Path

import torch

from laeutils.core.io import atomic_open


class CheckpointError(ValueError):
    """A checkpoint file is missing, corrupt, of another kind, or not the final epoch."""


DIGEST_KEY = "sha256"


def state_digest(state) -> str:
    """sha256 over every tensor (name, dtype, shape, bytes) and plain value of a checkpoint, in order."""
    h = hashlib.sha256()

    def walk(obj, where: str):
        if isinstance(obj, torch.Tensor):
            t = obj.detach().cpu().contiguous()
            h.update(f"{where}:{t.dtype}:{tuple(t.shape)}:".encode())
            h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
        elif isinstance(obj, dict):
            for k in obj:
                if where or k != DIGEST_KEY:
                    walk(obj[k], f"{where}/{k}")
        elif isinstance(obj, (list, tuple)):
            for i, v in enumerate(obj):
                walk(v, f"{where}[{i}]")
        else:
            h.update(f"{where}={obj!r};".encode())

    walk(state, "")
    return h.hexdigest()


def save_checkpoint(path: Path, state: dict) -> None:
    """Write `state` with its digest, atomically (stale temporary files of earlier killed saves are removed)."""
    with atomic_open(path, "wb") as f:
        torch.save({**state, DIGEST_KEY: state_digest(state)}, f)


def load_checkpoint(path: Path, model_keys: set[str] | None = None, model_name: str = "") -> dict:
    """Load and verify a checkpoint; model_keys: the keys its meta["model"] must have (RecMAE's, the AE's).

    A checkpoint written before digests existed loads with a warning (it cannot be verified)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist: run the stage that trains it (dvc repro)")
    if path.stat().st_size == 0:
        raise CheckpointError(f"checkpoint {path} is empty (a killed write?): delete it and rerun the stage")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # unpickling errors come in many types
        raise CheckpointError(f"{path} is not a readable checkpoint (corrupt or another file): {type(e).__name__}: {e}") from e
    if not isinstance(state, dict) or not {"model", "meta", "config", "epoch"} <= set(state):
        raise CheckpointError(f"{path} is not a training checkpoint of this project (keys: "
                              f"{sorted(state) if isinstance(state, dict) else type(state).__name__})")
    if DIGEST_KEY in state:
        if state_digest(state) != state[DIGEST_KEY]:
            raise CheckpointError(f"{path} is corrupt: its tensors do not match the stored sha256; delete it and rerun")
    else:
        warnings.warn(f"{path.name} has no checksum (written before checksums existed): loaded unverified", stacklevel=2)
    if model_keys is not None and set(state["meta"].get("model", {})) != set(model_keys):
        raise CheckpointError(f"{path} does not hold a {model_name or 'matching'} model "
                              f"(its model config has keys {sorted(state['meta'].get('model', {}))})")
    return state
