"""RecMAE-TPS (beyond the paper): RecMAE given the thin-plate spline of the sensed cells and trained to
predict what the spline misses.

Input x: [B, C=3, T, H, W] = (normalised dBm with unsensed pixels 0, pixel mask, TPS prior). The encoder
is RecMAE's (dual mask: pixel mask + a dropped fraction r_patch of tokens); the decoder additionally gets
the prior's patch embedding at every token, so a dropped token still knows the spline there. The head is
zero at initialisation: an untrained model returns the TPS map exactly, and training can only add what
the spline cannot see (street canyons, shadowing, the UEs' motion across the slot's frames).

    reconstruction = TPS(sensed) + RecMAE-TPS(sensed, mask, TPS(sensed))

TPS is linear in the readings and reproduces affine functions, so the spline of normalised readings is the
normalised spline of the dBm readings: the prior is computed once, in either unit. Training draws the
sensing ratio of each batch from `train_sensing_ratios`, so one model serves every ρ of Table II.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import torch
from torch import nn

from laeutils.core.checkpoint import load_checkpoint
from laeutils.core.device import OnDevice
from laeutils.reconstruction.api import Reconstructor, cell_centres_xy
from laeutils.reconstruction.interpolators import TPSReconstructor
from laeutils.reconstruction.learned import Normaliser, random_pixel_masks
from laeutils.reconstruction.recmae import RecMAE, model_config, patchify, unpatchify
from laeutils.reconstruction.recmae_fit import (  # RecMAE's model keys and inference
    MODEL_KEYS,
    inference_draws,
    mean_over_draws,
)
from laeutils.reconstruction.training import TrainConfig, check_complete, fit


@lru_cache(maxsize=4)
def _kernel_table(h: int, w: int) -> torch.Tensor:
    """φ(r) = r² log r (0 at r = 0) between every pair of the H·W cell centres, r in cells. -> [H·W, H·W] float64"""
    grid = torch.from_numpy(cell_centres_xy((h, w), 1.0))
    d2 = torch.cdist(grid, grid).square_()
    return torch.xlogy(d2, d2).mul_(0.5)


def tps_batch(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Thin-plate spline (degree-1 polynomial, no smoothing) of each sample's sensed cells, all frames at once.

    values: [B, T, H, W], mask: [B, H, W] bool with the same number k of sensed cells in every sample
    -> [B, T, H, W] (values' dtype; the system is solved in float64, coordinates in cells: the spline is
    scale-invariant).
    The same function as `TPSReconstructor` (scipy's RBFInterpolator), batched for training; 1 <= k < 4 gives
    the mean of the readings, as there; k = 0 (nothing sensed) is an error, as there is nothing to interpolate."""
    b, t, h, w = values.shape
    flat = mask.reshape(b, h * w)
    counts = flat.sum(1)
    if not (counts == counts[0]).all():
        raise ValueError(f"tps_batch needs the same number of sensed cells per sample, got {counts.tolist()}")
    k = int(counts[0])
    if k == 0:
        raise ValueError("tps_batch: mask senses no cell in any sample (k = 0); a spline needs at least one reading")
    z = values.reshape(b, t, h * w).double()
    if k < 4:
        mean = (z * flat[:, None]).sum(-1, keepdim=True) / k
        return mean.expand(b, t, h * w).reshape(b, t, h, w).to(values.dtype)
    phi, grid = _kernel_table(h, w), torch.from_numpy(cell_centres_xy((h, w), 1.0))  # [HW, HW], [HW, 2]
    idx = flat.nonzero()[:, 1].reshape(b, k)                                          # row-major: per sample
    zk = torch.gather(z, 2, idx[:, None].expand(b, t, k))                             # [B, T, k]
    poly = torch.cat([torch.ones(b, k, 1, dtype=torch.float64), grid[idx]], dim=2)    # [B, k, 3]
    lhs = torch.zeros(b, k + 3, k + 3, dtype=torch.float64)
    lhs[:, :k, :k] = phi[idx[:, :, None], idx[:, None, :]]
    lhs[:, :k, k:], lhs[:, k:, :k] = poly, poly.transpose(1, 2)
    rhs = torch.cat([zk.transpose(1, 2), torch.zeros(b, 3, t, dtype=torch.float64)], dim=1)  # [B, k+3, T]
    # numpy's LAPACK: torch 2.13's batched float64 solve with 2 MKL threads fails on this CPU
    # ("Intel oneMKL ERROR: Parameter 6 was incorrect on entry to DLASWP") and does not return
    coef = torch.from_numpy(np.linalg.solve(lhs.numpy(), rhs.numpy()))
    # evaluated in float64 too: in float32 the large kernel values cancel to errors of ~0.1 dB
    grid_poly = torch.cat([torch.ones(h * w, 1, dtype=torch.float64), grid], dim=1)  # [HW, 3]
    rows = phi[idx]                                                                  # [B, k, HW] (φ is symmetric)
    out = coef[:, :k].transpose(1, 2) @ rows + coef[:, k:].transpose(1, 2) @ grid_poly.T
    return out.reshape(b, t, h, w).to(values.dtype)


def model_input(values_norm: torch.Tensor, mask: torch.Tensor, prior_norm: torch.Tensor) -> torch.Tensor:
    """[B, T, H, W] values, mask ([B, H, W] or [B, T, H, W]) and prior -> x [B, 3, T, H, W] (unsensed values 0)."""
    m = (mask if mask.dim() == 4 else mask[:, None].expand_as(values_norm)).to(values_norm.dtype)
    return torch.stack([values_norm * m, m, prior_norm], dim=1)


class RecMAETPS(RecMAE):
    """forward(x [B, 3, T, H, W], r_patch) -> (residual [B, N, P_t·P_h·P_w], dropped [B, N] bool)."""

    def __init__(self, **kw):
        super().__init__(**kw, in_chans=3)
        self.prior_embed = nn.Conv3d(1, kw["dim"], kernel_size=self.patch, stride=self.patch)
        nn.init.zeros_(self.head.weight)  # starts as the spline itself
        nn.init.zeros_(self.head.bias)

    @classmethod
    def from_params(cls, params: dict) -> "RecMAETPS":
        return cls(**model_config(params))

    def forward(self, x: torch.Tensor, r_patch: float, generator: torch.Generator | None = None,
                ids_keep: torch.Tensor | None = None):
        h, ids_keep, dropped = self.encode(x, r_patch, generator, ids_keep)
        prior = self.prior_embed(x[:, 2:3]).flatten(2).transpose(1, 2)  # the spline at every token
        return self.decode(h, ids_keep, prior), dropped


def residual_loss(model: RecMAETPS, slots_norm: torch.Tensor, idx: torch.Tensor, generator: torch.Generator,
                  sensing_ratios: list[float], r_patch: float, std_db: float):
    """Eq. (loss_spatial) on the residual truth − TPS, all N tokens, at a sensing ratio drawn per batch.

    Logged beside the loss (dB², unsensed pixels): the reconstruction's error and the spline's alone."""
    target = slots_norm[idx]
    rho = sensing_ratios[int(torch.randint(len(sensing_ratios), (1,), generator=generator))]
    mask = random_pixel_masks(len(idx), target.shape[-2:], rho, generator)
    prior = tps_batch(target, mask)
    pred, _ = model(model_input(target, mask, prior), r_patch, generator)
    loss = ((pred - patchify(target - prior, model.patch)) ** 2).mean()
    with torch.no_grad():
        unsensed = ~mask[:, None].expand_as(target)
        rec = prior + unpatchify(pred, model.patch, target.shape[1:])
        extra = {name: ((v - target) ** 2).masked_select(unsensed).mean().item() * std_db**2
                 for name, v in (("mse_unobserved_db2", rec), ("tps_mse_unobserved_db2", prior))}
    return loss, extra


def train_recmae_tps(params: dict, train_maps_dbm: np.ndarray, checkpoint: Path, progress: bool = True,
                     stop_after_epochs: int | None = None, on_mismatch: str = "raise", device: str | torch.device = "cpu"):
    """Train RecMAE-TPS (architecture: params["recmae"], optimiser and masks: params["recmae_tps"]) on slots
    [S, T, H, W] dBm, on `device`; resumes from `checkpoint`. -> (model, normaliser, history)."""
    sec = params["recmae_tps"]
    cfg = TrainConfig.of(sec)
    torch.manual_seed(cfg.seed)
    model = RecMAETPS.from_params(params)
    norm = Normaliser.fit(train_maps_dbm)
    slots = torch.from_numpy((np.asarray(train_maps_dbm, np.float32) - norm.mean_dbm) / norm.std_db)
    ratios = [float(r) for r in sec["train_sensing_ratios"]]
    meta = {"model": model_config(params), "normaliser": {"mean_dbm": norm.mean_dbm, "std_db": norm.std_db},
            "prior": "tps", "train_sensing_ratios": ratios, "r_patch": sec["r_patch"], "n_train": len(slots)}

    def loss_fn(m, idx, gen):
        return residual_loss(m, slots, idx, gen, ratios, sec["r_patch"], norm.std_db)

    history = fit(model, loss_fn, len(slots), cfg, checkpoint, meta, progress, stop_after_epochs, on_mismatch,
                  "RecMAE-TPS epochs", device)
    return model.eval(), norm, history


class RecMAETPSReconstructor(Reconstructor):
    """RecMAE-TPS behind the shared API: the prior is `TPSReconstructor` (Table II's TPS row) of the sensed
    cells; r_patch, patch_draws, seed, keep_observed, device as for `RecMAEReconstructor`."""

    name = "RecMAE-TPS (ours)"
    SLUG = "recmae_tps"

    def __init__(self, model: RecMAETPS, norm: Normaliser, *, cell_m: float, r_patch: float, patch_draws: int = 1,
                 batch_size: int = 16, seed: int = 0, keep_observed: bool = True, device: str | torch.device = "cpu"):
        self.model, self.norm, self.r_patch, self.device = model.eval(), norm, float(r_patch), torch.device(device)
        self.prior = TPSReconstructor(cell_m)
        self.batch_size, self.seed, self.keep_observed = batch_size, seed, keep_observed
        self.draws = inference_draws(self.model, self.r_patch, patch_draws, seed)

    @classmethod
    def from_checkpoint(cls, path: str | Path, *, cell_m: float, require_complete: bool = True,
                        **kw) -> "RecMAETPSReconstructor":
        state = load_checkpoint(Path(path), MODEL_KEYS, "RecMAE-TPS")
        if state["meta"].get("prior") != "tps":
            raise ValueError(f"{path} is not a RecMAE-TPS checkpoint (meta has no prior 'tps'): a RecMAE one?")
        check_complete(state, Path(path), require_complete)
        model = RecMAETPS(**state["meta"]["model"])
        model.load_state_dict(state["model"])
        return cls(model, Normaliser(**state["meta"]["normaliser"]), cell_m=cell_m, **kw)

    def _reconstruct(self, observed: np.ndarray, mask: np.ndarray) -> np.ndarray:
        want = (self.model.frames, *self.model.size)
        if observed.shape[1:] != want:
            raise ValueError(f"this RecMAE-TPS was trained on slots of [T, H, W] = {list(want)}, "
                             f"got {list(observed.shape[1:])}")
        prior_dbm = self.prior.reconstruct(observed, mask, dtype=np.float32)
        run = OnDevice(self.model, self.device)
        out = np.empty_like(observed)
        mean, std = self.norm.mean_dbm, self.norm.std_db
        with torch.inference_mode():
            for s in range(0, len(observed), self.batch_size):
                sl = slice(s, s + self.batch_size)
                obs = torch.from_numpy((observed[sl] - mean) / std)
                prior = torch.from_numpy((prior_dbm[sl] - mean) / std)
                pred = mean_over_draws(run, model_input(obs, torch.from_numpy(mask[sl].copy()), prior), self.draws)
                out[sl] = (prior + unpatchify(pred, self.model.patch, obs.shape[1:])).numpy() * std + mean
        return np.where(mask, observed, out) if self.keep_observed else out
