"""A small, resumable training loop shared by the learned reconstructors (RecMAE, AE).

AdamW, linear warm-up then cosine decay to 0 (per step), a seeded permutation and seeded masks
per epoch (torch.Generator seeded by (seed, epoch), so a resumed run draws exactly what an
uninterrupted one would), a progress bar, and atomic checkpoints every `checkpoint_every` epochs and
at the end. The model runs on the `device` passed in (the CPU by default), its forward under bf16 autocast
when the section's `precision` is 'bf16'; data, masks and the loss stay on the CPU. Checkpoints hold
only tensors and plain Python values (load with weights_only=True) and a sha256 digest of them, checked
on load. Training stops with `NonFiniteError` at the first non-finite
loss or gradient, naming the epoch and step.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict
from pathlib import Path
from typing import Callable

import torch

from laeutils.core import device as D
from laeutils.core import shipped
from laeutils.core.checkpoint import DIGEST_KEY, CheckpointError, load_checkpoint, save_checkpoint
from laeutils.core.paths import rel
from laeutils.core.progress import bar as progress_bar
from laeutils.core.settings import Training

TrainConfig = Training
"""The optimiser settings of one training run: the keys every trained model's section shares (laeutils.core.settings),
checked when built; `TrainConfig.of(params[section])` takes them from a section."""


# keys added to TrainConfig since checkpoints were first written, with the value those checkpoints were trained at
LEGACY_CONFIG = {"precision": "fp32"}


def saved_config(state: dict) -> dict:
    """A checkpoint's TrainConfig as a dict; a key added since it was written takes its LEGACY_CONFIG value
    (a checkpoint from before `precision` existed was trained in fp32)."""
    return {**LEGACY_CONFIG, **state["config"]}


def lr_at(step: int, total_steps: int, warmup_steps: int, peak: float) -> float:
    """Linear warm-up from peak/warmup to peak, then cosine decay to 0 at total_steps."""
    if step < warmup_steps:
        return peak * (step + 1) / warmup_steps
    progress = (step - warmup_steps) / max(1, total_steps - warmup_steps)
    return 0.5 * peak * (1 + math.cos(math.pi * min(1.0, progress)))


def epoch_generator(seed: int, epoch: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed * 1_000_003 + epoch)


class NonFiniteError(FloatingPointError):
    """Training produced a non-finite loss or gradient."""


def check_complete(state: dict, path: Path, require_complete: bool) -> None:
    """Refuse (or warn about) a checkpoint that has not reached its configured number of epochs."""
    done, total = state["epoch"], state["config"]["epochs"]
    if done < total and "snapshot_of" not in state:  # a long run's snapshot is complete as what it is
        msg = f"{path} holds epoch {done} of {total}: training is not finished"
        if require_complete:
            raise CheckpointError(msg + " (pass require_complete=False to use it anyway)")
        warnings.warn(msg, stacklevel=3)


LossFn = Callable[[torch.nn.Module, torch.Tensor, torch.Generator], tuple[torch.Tensor, dict]]


def _setting_diffs(state: dict, cfg: TrainConfig, meta: dict) -> list[str]:
    """The settings (config, meta) in which a checkpoint differs from `cfg` and `meta` (`shipped.differing`)."""
    return shipped.differing(saved_config(state), asdict(cfg), "config") + shipped.differing(state["meta"], meta, "meta")


def settings_mismatch(state: dict, cfg: TrainConfig, meta: dict) -> str | None:
    """Why a (shipped) checkpoint is not the finished training of `cfg` and `meta`, or None if it is."""
    diffs = _setting_diffs(state, cfg, meta)
    if not diffs and state["epoch"] < cfg.epochs:
        diffs = [f"it holds epoch {state['epoch']} of {cfg.epochs}"]
    return shipped.reason(diffs)


def fit(model: torch.nn.Module, loss_fn: LossFn, n_train: int, cfg: TrainConfig, checkpoint: Path,
        meta: dict | None = None, progress: bool = True, stop_after_epochs: int | None = None,
        on_mismatch: str = "raise", desc: str | None = None, device: str | torch.device = "cpu") -> list[dict]:
    """Train `model` in place; resume from `checkpoint` if it exists. Returns the per-epoch history.

    loss_fn(model, idx, generator) -> (loss, extra metrics) for the training samples `idx` [B].
    `meta` (plain values: model config, normalisation...) is stored in the checkpoint; a checkpoint with another
    TrainConfig or meta (`shipped.same`: floats within its REL_TOL) is never continued: on_mismatch="raise" stops
    with an error, "restart" starts afresh (the pipeline's choice: a changed parameter means a new run).
    A missing checkpoint is first sought among the shipped ones (`laeutils.core.shipped`: same settings only).
    `stop_after_epochs` ends the call early (as an interruption would), after checkpointing.
    desc labels the progress bar (e.g. "RecMAE epochs"). loss_fn receives the model wrapped in
    `device.OnDevice` (on `device`, with cfg.precision): tensors in and out on the CPU.
    """
    checkpoint = Path(checkpoint)
    meta = meta or {}
    runner = D.OnDevice(model, device, cfg.precision)  # moves the model before the optimiser sees it
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps_per_epoch = math.ceil(n_train / cfg.batch_size)
    total, warmup = cfg.epochs * steps_per_epoch, cfg.warmup_epochs * steps_per_epoch
    start, history = 0, []
    if on_mismatch not in ("raise", "restart"):
        raise ValueError(f"on_mismatch={on_mismatch!r} must be 'raise' or 'restart'")
    if n_train < 1:
        raise ValueError(f"n_train={n_train}: there are no training samples")
    shipped.adopt(checkpoint, lambda s: settings_mismatch(s, cfg, meta))  # the shipped checkpoint: copied, or found
    state = load_checkpoint(checkpoint) if checkpoint.exists() else None
    if state is not None and _setting_diffs(state, cfg, meta):
        if on_mismatch == "raise":
            raise ValueError(f"{checkpoint} was written with another configuration: "
                             f"{state['config']} / {state['meta']}; delete it to start afresh")
        print(f"{checkpoint} holds another configuration: training from scratch")
        state = None
    if state is not None:
        model.load_state_dict(state["model"])
        start, history = state["epoch"], state["history"]
        if "optimizer" in state:
            opt.load_state_dict(state["optimizer"])
        elif start < cfg.epochs:  # a finished run shipped without it (laeutils.core.shipped.LEAN) never resumes
            raise CheckpointError(f"{rel(checkpoint)} holds epoch {start} of {cfg.epochs} but no optimiser state, so "
                                  "its training cannot resume: delete it to train from scratch")
        if DIGEST_KEY not in state:  # a checkpoint from before digests: add one, the tensors are unchanged
            save_checkpoint(checkpoint, state)
    bar = progress_bar(range(start, cfg.epochs), desc=desc or f"{checkpoint.parent.name} epochs", disable=not progress,
                       initial=start, total=cfg.epochs)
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
            loss, extra = loss_fn(runner, idx, gen)
            if not torch.isfinite(loss):
                raise NonFiniteError(f"non-finite training loss {loss.item()} at epoch {epoch + 1}, step {b + 1}: "
                                     "check the data (verify the dataset) and the learning rate")
            opt.zero_grad(set_to_none=True)
            loss.backward()
            grads = [p.grad for p in model.parameters() if p.grad is not None]
            if grads and not torch.isfinite(torch.nn.utils.get_total_norm(grads)):
                raise NonFiniteError(f"non-finite gradient at epoch {epoch + 1}, step {b + 1}")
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
