"""A small, resumable training loop shared by the learned reconstructors (RecMAE, AE).

AdamW, linear warm-up then cosine decay to 0 (per step), a seeded permutation and seeded masks
per epoch (torch.Generator seeded by (seed, epoch), so a resumed run draws exactly what an
uninterrupted one would), a tqdm bar, and atomic checkpoints every `checkpoint_every` epochs and
at the end. Checkpoints hold only tensors and plain Python values: load with weights_only=True.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import torch
from tqdm.auto import tqdm

from laeutils.io import atomic_open


@dataclass(frozen=True)
class TrainConfig:
    epochs: int
    batch_size: int
    lr: float
    weight_decay: float
    warmup_epochs: int
    checkpoint_every: int
    seed: int

    @classmethod
    def from_section(cls, section: dict) -> "TrainConfig":
        return cls(**{k: section[k] for k in cls.__dataclass_fields__})


def lr_at(step: int, total_steps: int, warmup_steps: int, peak: float) -> float:
    """Linear warm-up from peak/warmup to peak, then cosine decay to 0 at total_steps."""
    if step < warmup_steps:
        return peak * (step + 1) / warmup_steps
    progress = (step - warmup_steps) / max(1, total_steps - warmup_steps)
    return 0.5 * peak * (1 + math.cos(math.pi * min(1.0, progress)))


def epoch_generator(seed: int, epoch: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed * 1_000_003 + epoch)


def save_checkpoint(path: Path, state: dict) -> None:
    with atomic_open(path, "wb") as f:
        torch.save(state, f)


def load_checkpoint(path: Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=True)


LossFn = Callable[[torch.nn.Module, torch.Tensor, torch.Generator], tuple[torch.Tensor, dict]]


def fit(model: torch.nn.Module, loss_fn: LossFn, n_train: int, cfg: TrainConfig, checkpoint: Path,
        meta: dict | None = None, progress: bool = True, stop_after_epochs: int | None = None,
        on_mismatch: str = "raise") -> list[dict]:
    """Train `model` in place; resume from `checkpoint` if it exists. Returns the per-epoch history.

    loss_fn(model, idx, generator) -> (loss, extra metrics) for the training samples `idx` [B].
    `meta` (plain values: model config, normalisation...) is stored in the checkpoint; a checkpoint
    with another TrainConfig or meta is never continued: on_mismatch="raise" stops with an error,
    "restart" starts afresh (the pipeline's choice: a changed parameter means a new run).
    `stop_after_epochs` ends the call early (as an interruption would), after checkpointing.
    """
    checkpoint = Path(checkpoint)
    meta = meta or {}
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps_per_epoch = math.ceil(n_train / cfg.batch_size)
    total, warmup = cfg.epochs * steps_per_epoch, cfg.warmup_epochs * steps_per_epoch
    start, history = 0, []
    if on_mismatch not in ("raise", "restart"):
        raise ValueError(f"on_mismatch={on_mismatch!r} must be 'raise' or 'restart'")
    state = load_checkpoint(checkpoint) if checkpoint.exists() else None
    if state is not None and (state["config"] != asdict(cfg) or state["meta"] != meta):
        if on_mismatch == "raise":
            raise ValueError(f"{checkpoint} was written with another configuration: "
                             f"{state['config']} / {state['meta']}; delete it to start afresh")
        print(f"{checkpoint} holds another configuration: training from scratch")
        state = None
    if state is not None:
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        start, history = state["epoch"], state["history"]
    bar = tqdm(range(start, cfg.epochs), desc=checkpoint.stem, disable=not progress, initial=start, total=cfg.epochs)
    for epoch in bar:
        model.train()
        gen = epoch_generator(cfg.seed, epoch)
        perm = torch.randperm(n_train, generator=gen)
        t0, sums, count = time.perf_counter(), {}, 0
        for b in range(steps_per_epoch):
            lr = lr_at(epoch * steps_per_epoch + b, total, warmup, cfg.lr)
            for g in opt.param_groups:
                g["lr"] = lr
            idx = perm[b * cfg.batch_size:(b + 1) * cfg.batch_size]
            loss, extra = loss_fn(model, idx, gen)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            for k, v in {"loss": loss.item(), **extra}.items():
                sums[k] = sums.get(k, 0.0) + v * len(idx)
            count += len(idx)
        row = {"epoch": epoch + 1, "lr": lr, "time_s": time.perf_counter() - t0, **{k: v / count for k, v in sums.items()}}
        history.append(row)
        bar.set_postfix(loss=f"{row['loss']:.4f}")
        done = epoch + 1
        if done % cfg.checkpoint_every == 0 or done == cfg.epochs or done == stop_after_epochs:
            save_checkpoint(checkpoint, {"model": model.state_dict(), "optimizer": opt.state_dict(), "epoch": done,
                                         "history": history, "config": asdict(cfg), "meta": meta})
        if stop_after_epochs is not None and done >= stop_after_epochs:
            break
    return history
