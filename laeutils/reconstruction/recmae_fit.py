"""Training and inference glue for RecMAE: normalisation, the dual-mask loss, the reconstructor.

Training (Algorithm 1, Procedure 1): a random pixel mask at the training sensing ratio, drawn
afresh for every sample of every batch and constant over the slot's frames; a random patch mask
of ratio r_patch; loss = MSE between reconstructed and true patches over all N tokens
(Eq. loss_spatial), in normalised units. Reported alongside: the error on unsensed pixels (dB²).
"""
from __future__ import annotations

import copy
import time
from pathlib import Path

import numpy as np
import torch

from laeutils.core.checkpoint import load_checkpoint
from laeutils.core.device import OnDevice, without_mha_fastpath
from laeutils.core.io import sha256_file
from laeutils.reconstruction.api import Reconstructor
from laeutils.reconstruction.learned import Normaliser, random_pixel_masks
from laeutils.reconstruction.recmae import RecMAE, model_config, patchify, shared_token_masks, unpatchify
from laeutils.reconstruction.training import TrainConfig, check_complete, fit


def model_input(values_norm: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """[B, T, H, W] normalised values and bool mask ([B, H, W] or [B, T, H, W]) -> x [B, 2, T, H, W].

    Unsensed pixels get the neutral value 0 (the training mean) and the mask is the second channel,
    so an unsensed pixel is never mistaken for a reading of the mean power.
    """
    m = mask if mask.dim() == 4 else mask[:, None].expand_as(values_norm)
    m = m.to(values_norm.dtype)
    return torch.stack([values_norm * m, m], dim=1)


def recmae_loss(model: RecMAE, slots_norm: torch.Tensor, idx: torch.Tensor, generator: torch.Generator,
                sensing_ratio: float, r_patch: float, std_db: float, mask_fn=None):
    """Eq. (loss_spatial) on the slots `idx`, with fresh pixel and patch masks.

    mask_fn(batch, generator) -> [B, H, W] bool overrides the uniform random pixel masks (the planning
    stage trains on UAV-footprint masks)."""
    target = slots_norm[idx]
    mask = (mask_fn(len(idx), generator) if mask_fn is not None
            else random_pixel_masks(len(idx), target.shape[-2:], sensing_ratio, generator))
    pred, _ = model(model_input(target, mask), r_patch, generator)
    loss = ((pred - patchify(target, model.patch)) ** 2).mean()
    with torch.no_grad():
        err = (unpatchify(pred, model.patch, target.shape[1:]) - target) ** 2
        unobs = err.masked_select(~mask[:, None].expand_as(err)).mean().item() * std_db**2
    return loss, {"mse_unobserved_db2": unobs}


def train_recmae(params: dict, train_maps_dbm: np.ndarray, checkpoint: Path, progress: bool = True,
                 stop_after_epochs: int | None = None, on_mismatch: str = "raise", train_section: str = "recmae",
                 mask_fn=None, mask_name: str = "uniform", init_from: Path | None = None,
                 device: str | torch.device = "cpu"):
    """Train RecMAE on slots [S, T, H, W] dBm; resumes from `checkpoint`. -> (model, normaliser, history).

    train_section: the params section with the optimiser settings ("recmae", or "planning_rec" to
    fine-tune); mask_fn/mask_name: the pixel masks to train on; init_from: a checkpoint whose
    weights and normalisation start the run (fine-tuning); device: where the model trains (stage.device)."""
    rm = params["recmae"]
    cfg = TrainConfig.of(params[train_section])
    torch.manual_seed(cfg.seed)
    model = RecMAE.from_params(params)
    norm = Normaliser.fit(train_maps_dbm)
    if init_from is not None:
        state = load_checkpoint(Path(init_from), MODEL_KEYS, "RecMAE")
        check_complete(state, Path(init_from), require_complete=True)
        if state["meta"]["model"] != model_config(params):
            raise ValueError(f"{init_from} holds another model {state['meta']['model']}, expected {model_config(params)}")
        model.load_state_dict(state["model"])
        norm = Normaliser(**state["meta"]["normaliser"])
    slots = torch.from_numpy((np.asarray(train_maps_dbm, np.float32) - norm.mean_dbm) / norm.std_db)
    meta = {"model": model_config(params), "normaliser": {"mean_dbm": norm.mean_dbm, "std_db": norm.std_db},
            "sensing_ratio": rm["train_sensing_ratio"], "r_patch": rm["r_patch"], "n_train": len(slots)}
    if mask_fn is not None or init_from is not None:  # fine-tuning runs record what they started from
        meta.update(masks=mask_name, section=train_section,
                    init_from=f"{Path(init_from).parent.name}/{Path(init_from).name}" if init_from else None,
                    init_sha256=sha256_file(init_from) if init_from else None)

    def loss_fn(m, idx, gen):
        return recmae_loss(m, slots, idx, gen, rm["train_sensing_ratio"], rm["r_patch"], norm.std_db, mask_fn)

    desc = "RecMAE epochs" if train_section == "recmae" else f"RecMAE fine-tuning epochs ({train_section})"
    history = fit(model, loss_fn, len(slots), cfg, checkpoint, meta, progress, stop_after_epochs, on_mismatch, desc,
                  device)
    return model.eval(), norm, history


MODEL_KEYS = {"frames", "size", "patch", "dim", "encoder_layers", "decoder_layers", "heads", "mlp_ratio"}


def inference_draws(model: RecMAE, r_patch: float, patch_draws: int, seed: int) -> torch.Tensor | None:
    """The inference patch masks of a reconstructor: ids_keep [patch_draws, n_keep] shared by every slot
    (common random numbers, drawn once from `seed`), or None when r_patch is 0 (every token kept, one pass)."""
    if not 0 <= r_patch < 1:
        raise ValueError(f"r_patch = {r_patch!r} must lie in [0, 1) (the share of tokens dropped at inference)")
    if isinstance(patch_draws, bool) or not isinstance(patch_draws, (int, np.integer)) or patch_draws < 1:
        raise ValueError(f"patch_draws = {patch_draws!r} must be an integer >= 1 (inference patch-mask draws)")
    return None if r_patch == 0 else shared_token_masks(int(patch_draws), model.n_tokens, r_patch, seed)


def mean_over_draws(run, x: torch.Tensor, draws: torch.Tensor | None) -> torch.Tensor:
    """run(x, r_patch, ids_keep=...) -> pred [B, N, P], averaged over the shared masks `draws` [K, n_keep]
    (Algorithm 1's expectation over the inference patch mask, estimated by K draws); one pass when None."""
    with without_mha_fastpath():
        if draws is None:
            return run(x, 0.0)[0]
        return sum(run(x, 0.0, ids_keep=ids)[0] for ids in draws) / len(draws)


class RecMAEReconstructor(Reconstructor):
    """RecMAE behind the shared API. r_patch: patch-mask ratio at inference (Algorithm 1 uses r_patch > 0).
    The reconstruction is the mean over `patch_draws` inference patch masks drawn once from `seed` and shared
    by every slot, so a slot's output is a function of its own (observed, mask): the same at any row of any
    call. keep_observed: put the sensed values back into the output (the reconstruction honours the readings);
    precision: 'bf16' runs the forward under bf16 autocast (native on AVX-512 bf16 / AMX CPUs and GPUs, emulated
    and slow elsewhere: `device.native_bf16`); device: where the forward runs (stage.device), the CPU by default."""

    name = "RecMAE"

    def __init__(self, model: RecMAE, norm: Normaliser, *, r_patch: float, patch_draws: int = 1,
                 batch_size: int = 16, seed: int = 0, keep_observed: bool = True, precision: str = "fp32",
                 device: str | torch.device = "cpu"):
        self.model, self.norm, self.r_patch, self.device = model.eval(), norm, float(r_patch), torch.device(device)
        self.batch_size, self.seed, self.keep_observed, self.precision = batch_size, seed, keep_observed, precision
        self.draws = inference_draws(self.model, self.r_patch, patch_draws, seed)

    @classmethod
    def from_checkpoint(cls, path: str | Path, require_complete: bool = True, **kw) -> "RecMAEReconstructor":
        """The reconstructor of a verified checkpoint; one short of its final epoch is refused
        (require_complete=True) or used with a warning."""
        state = load_checkpoint(Path(path), MODEL_KEYS, "RecMAE")
        check_complete(state, Path(path), require_complete)
        model = RecMAE(**state["meta"]["model"])
        model.load_state_dict(state["model"])
        return cls(model, Normaliser(**state["meta"]["normaliser"]), **kw)

    def _reconstruct(self, observed: np.ndarray, mask: np.ndarray) -> np.ndarray:
        want = (self.model.frames, *self.model.size)
        if observed.shape[1:] != want:
            raise ValueError(f"this RecMAE was trained on slots of [T, H, W] = {list(want)}, got {list(observed.shape[1:])}")
        run = OnDevice(self.model, self.device, self.precision)
        out = np.empty_like(observed)
        with torch.inference_mode():
            for s in range(0, len(observed), self.batch_size):
                obs = torch.from_numpy((observed[s:s + self.batch_size] - self.norm.mean_dbm) / self.norm.std_db)
                m = torch.from_numpy(mask[s:s + self.batch_size].copy())
                pred = mean_over_draws(run, model_input(obs, m), self.draws)
                rec = unpatchify(pred, self.model.patch, obs.shape[1:]).numpy() * self.norm.std_db + self.norm.mean_dbm
                out[s:s + self.batch_size] = rec
        if self.keep_observed:
            out = np.where(mask, observed, out)
        return out


def time_train_steps(params: dict, variants: list[dict], steps: int = 2, n_train: int | None = None) -> list[dict]:
    """Seconds per training step (batch_size slots, forward + backward + AdamW) for model-size variants.

    Each variant overrides recmae keys (embed_dim, encoder_layers, ...); the estimate of one epoch
    is steps-per-epoch × the measured step time. Random data: only the cost is measured.
    """
    rows = []
    n_train = n_train or params["dataset"]["train_episodes"] * params["dataset"]["slots_per_episode"]
    for v in variants:
        p = copy.deepcopy(params)
        p["recmae"].update(v)
        model = RecMAE.from_params(p)
        opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
        bs, t = p["recmae"]["batch_size"], p["dataset"]["frames_per_slot"]
        h = w = model.size[0]
        slots = torch.randn(bs, t, h, w)
        gen = torch.Generator().manual_seed(0)
        times = []
        for i in range(steps + 1):  # the first step warms up
            t0 = time.perf_counter()
            loss, _ = recmae_loss(model, slots, torch.arange(bs), gen, p["recmae"]["train_sensing_ratio"],
                                  p["recmae"]["r_patch"], 1.0)
            opt.zero_grad()
            loss.backward()
            opt.step()
            times.append(time.perf_counter() - t0)
        step_s = float(np.mean(times[1:]))
        epoch_s = step_s * -(-n_train // bs)
        rows.append({**v, "params_M": sum(q.numel() for q in model.parameters()) / 1e6, "step_s": step_s,
                     "epoch_s": epoch_s, "epochs_in_20_min": int(1200 // epoch_s)})
    return rows
