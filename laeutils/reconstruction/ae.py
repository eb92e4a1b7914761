"""AE baseline: the deep completion autoencoder of Teganya & Romero (IEEE TWC 2021), adapted to slots.

Teganya & Romero feed a convolutional encoder–decoder the sampled map and the sampling mask as
two channels and train it with MSE to output the full map. The paper adapts it to temporal data
without saying how; we stack the slot's T frames as channels (input [B, T+1, H, W] = T normalised
value maps, 0 where unsensed, plus the mask), so the AE sees exactly the information RecMAE sees,
and it outputs all T frames. Encoder: three levels of two 3×3 convs + LeakyReLU and 2×2 average
pooling (64 → 8 cells), a bottleneck; decoder: three transposed-conv upsamplings with convs. No skip
connections: it is an autoencoder, not a U-Net.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

from laeutils.core.checkpoint import load_checkpoint
from laeutils.core.device import OnDevice
from laeutils.reconstruction.api import Reconstructor
from laeutils.reconstruction.learned import Normaliser, random_pixel_masks
from laeutils.reconstruction.training import TrainConfig, check_complete, fit


def _conv(cin, cout):
    return [nn.Conv2d(cin, cout, 3, padding=1), nn.LeakyReLU(0.1)]


class CompletionAE(nn.Module):
    """forward(x [B, T+1, H, W]) -> [B, T, H, W] normalised values."""

    def __init__(self, *, frames: int, width: int, latent: int):
        super().__init__()
        c1, c2, c3 = width, 2 * width, 4 * width
        self.frames, self.width, self.latent = frames, width, latent
        self.encoder = nn.Sequential(
            *_conv(frames + 1, c1), *_conv(c1, c1), nn.AvgPool2d(2),
            *_conv(c1, c2), *_conv(c2, c2), nn.AvgPool2d(2),
            *_conv(c2, c3), *_conv(c3, c3), nn.AvgPool2d(2),
            *_conv(c3, latent))
        self.decoder = nn.Sequential(
            *_conv(latent, c3),
            nn.ConvTranspose2d(c3, c3, 2, stride=2), nn.LeakyReLU(0.1), *_conv(c3, c2),
            nn.ConvTranspose2d(c2, c2, 2, stride=2), nn.LeakyReLU(0.1), *_conv(c2, c1),
            nn.ConvTranspose2d(c1, c1, 2, stride=2), nn.LeakyReLU(0.1), *_conv(c1, c1),
            nn.Conv2d(c1, frames, 3, padding=1))

    @classmethod
    def from_params(cls, params: dict) -> "CompletionAE":
        return cls(**ae_config(params))

    def forward(self, x):
        return self.decoder(self.encoder(x))


def ae_config(params: dict) -> dict:
    """The one mapping from parameters to CompletionAE's keyword arguments (also the checkpoint's meta["model"])."""
    return {"frames": params["dataset"]["frames_per_slot"], "width": params["ae"]["width"], "latent": params["ae"]["latent"]}


def ae_input(values_norm: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """[B, T, H, W] normalised values, [B, H, W] bool mask -> [B, T+1, H, W] (unsensed values set to 0)."""
    m = mask.to(values_norm.dtype)
    return torch.cat([values_norm * m[:, None], m[:, None]], dim=1)


def train_ae(params: dict, train_maps_dbm: np.ndarray, checkpoint: Path, progress: bool = True,
             stop_after_epochs: int | None = None, on_mismatch: str = "raise", device: str | torch.device = "cpu"):
    """Train on slots [S, T, H, W] dBm at the training sensing ratio, on `device`. -> (model, normaliser, history)."""
    a = params["ae"]
    cfg = TrainConfig.of(a)
    torch.manual_seed(cfg.seed)
    model = CompletionAE.from_params(params)
    norm = Normaliser.fit(train_maps_dbm)
    slots = torch.from_numpy((np.asarray(train_maps_dbm, np.float32) - norm.mean_dbm) / norm.std_db)
    ratio = params["recmae"]["train_sensing_ratio"]
    meta = {"model": ae_config(params),
            "normaliser": {"mean_dbm": norm.mean_dbm, "std_db": norm.std_db}, "sensing_ratio": ratio,
            "n_train": len(slots)}

    def loss_fn(m, idx, gen):
        target = slots[idx]
        mask = random_pixel_masks(len(idx), target.shape[-2:], ratio, gen)
        err = (m(ae_input(target, mask)) - target) ** 2
        unobs = err.detach().masked_select(~mask[:, None].expand_as(err)).mean().item() * norm.std_db**2
        return err.mean(), {"mse_unobserved_db2": unobs}

    history = fit(model, loss_fn, len(slots), cfg, checkpoint, meta, progress, stop_after_epochs, on_mismatch,
                  desc="AE epochs", device=device)
    return model.eval(), norm, history


class AEReconstructor(Reconstructor):
    """The completion AE behind the shared API; needs masks constant over the slot's frames. device: where the
    forward runs (stage.device), the CPU by default."""

    name = "AE"

    def __init__(self, model: CompletionAE, norm: Normaliser, batch_size: int = 16, keep_observed: bool = True,
                 device: str | torch.device = "cpu"):
        self.model, self.norm, self.batch_size, self.keep_observed = model.eval(), norm, batch_size, keep_observed
        self.device = torch.device(device)

    @classmethod
    def from_checkpoint(cls, path: str | Path, require_complete: bool = True, **kw) -> "AEReconstructor":
        """The reconstructor of a verified checkpoint; one short of its final epoch is refused
        (require_complete=True) or used with a warning."""
        state = load_checkpoint(Path(path), {"frames", "width", "latent"}, "completion AE")
        check_complete(state, Path(path), require_complete)
        model = CompletionAE(**state["meta"]["model"])
        model.load_state_dict(state["model"])
        return cls(model, Normaliser(**state["meta"]["normaliser"]), **kw)

    def _reconstruct(self, observed, mask):
        if observed.shape[1] != self.model.frames:
            raise ValueError(f"this AE was trained on slots of T = {self.model.frames} frames, got T = {observed.shape[1]}")
        if not (mask == mask[:, :1]).all():
            raise ValueError("AE needs the same mask in every frame of a slot ([B, H, W] masks)")
        out, run = np.empty_like(observed), OnDevice(self.model, self.device)
        with torch.inference_mode():
            for s in range(0, len(observed), self.batch_size):
                obs = torch.from_numpy((observed[s:s + self.batch_size] - self.norm.mean_dbm) / self.norm.std_db)
                m = torch.from_numpy(mask[s:s + self.batch_size, 0].copy())
                out[s:s + self.batch_size] = run(ae_input(obs, m)).numpy() * self.norm.std_db + self.norm.mean_dbm
        return np.where(mask, observed, out) if self.keep_observed else out
