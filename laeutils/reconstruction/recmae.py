"""RecMAE (Section IV-A): a VideoMAE-style masked autoencoder with a dual (pixel + patch) mask.

Input x: [B, C=2, T, H, W] = (normalised dBm with unsensed pixels set to 0, pixel mask).
Tubelets of (P_t, P_h, P_w) become N = T/P_t · H/P_h · W/P_w tokens of width D (Conv3d).
Fixed 1-D sin-cos positional table (Eq. sinusoid) over the token index, added in the encoder and
again in the decoder. A fraction r_patch of tokens is dropped; the encoder (L_e pre-norm blocks)
sees the visible tokens only; the decoder (L_d blocks) gets them plus a learned mask token at
every dropped index, and a linear head maps each token to its P_t·P_h·P_w pixels.
"""
from __future__ import annotations

import math

import torch
from torch import nn


def sincos_table(n_positions: int, dim: int, base: float = 10000.0) -> torch.Tensor:
    """Eq. (sinusoid): PE[n, 2k] = sin(n / base^(2k/D)), PE[n, 2k+1] = cos(n / base^(2k/D)). -> [n, D]"""
    n = torch.arange(n_positions, dtype=torch.float64)[:, None]
    freq = base ** (torch.arange(0, dim, 2, dtype=torch.float64) / dim)
    pe = torch.zeros(n_positions, dim, dtype=torch.float64)
    pe[:, 0::2] = torch.sin(n / freq)
    pe[:, 1::2] = torch.cos(n / freq)
    return pe.float()


def random_token_mask(batch: int, n_tokens: int, ratio: float, generator: torch.Generator | None = None):
    """Per sample, keep n_tokens − round(ratio·n_tokens) random tokens. -> ids_keep [B, n_keep], dropped [B, N] bool."""
    n_keep = n_tokens - int(round(ratio * n_tokens))
    noise = torch.rand(batch, n_tokens, generator=generator)
    ids_keep = noise.argsort(dim=1)[:, :n_keep].sort(dim=1).values
    dropped = torch.ones(batch, n_tokens, dtype=torch.bool)
    dropped.scatter_(1, ids_keep, False)
    return ids_keep, dropped


def shared_token_masks(n_draws: int, n_tokens: int, ratio: float, seed: int) -> torch.Tensor:
    """Algorithm 1's inference patch masks as common random numbers: n_draws masks drawn once from `seed`,
    each applied to every slot. -> ids_keep [n_draws, n_keep]. A slot's reconstruction then depends on its
    own input and the seed only, never on its row or on the other slots of a call."""
    return random_token_mask(n_draws, n_tokens, ratio, torch.Generator().manual_seed(seed))[0]


def patchify(x: torch.Tensor, patch: tuple[int, int, int]) -> torch.Tensor:
    """x: [B, T, H, W] -> [B, N, P_t·P_h·P_w], tokens in (t', h', w') order (as Conv3d flattens)."""
    b, t, h, w = x.shape
    pt, ph, pw = patch
    x = x.reshape(b, t // pt, pt, h // ph, ph, w // pw, pw)
    return x.permute(0, 1, 3, 5, 2, 4, 6).reshape(b, (t // pt) * (h // ph) * (w // pw), pt * ph * pw)


def unpatchify(p: torch.Tensor, patch: tuple[int, int, int], shape: tuple[int, int, int]) -> torch.Tensor:
    """p: [B, N, P_t·P_h·P_w] -> [B, T, H, W]; the inverse of `patchify`."""
    t, h, w = shape
    pt, ph, pw = patch
    b = p.shape[0]
    x = p.reshape(b, t // pt, h // ph, w // pw, pt, ph, pw).permute(0, 1, 4, 2, 5, 3, 6)
    return x.reshape(b, t, h, w)


def _blocks(dim: int, heads: int, mlp_ratio: float, depth: int) -> nn.ModuleList:
    return nn.ModuleList(nn.TransformerEncoderLayer(dim, heads, int(dim * mlp_ratio), dropout=0.0, activation="gelu",
                                                    batch_first=True, norm_first=True) for _ in range(depth))


class RecMAE(nn.Module):
    """forward(x [B, 2, T, H, W], r_patch) -> (pred [B, N, P_t·P_h·P_w], dropped [B, N] bool)."""

    def __init__(self, *, frames: int, size: tuple[int, int], patch: tuple[int, int, int], dim: int,
                 encoder_layers: int, decoder_layers: int, heads: int, mlp_ratio: float, in_chans: int = 2):
        super().__init__()
        self.patch, self.frames, self.size = tuple(patch), int(frames), tuple(size)
        self.grid = (frames // patch[0], size[0] // patch[1], size[1] // patch[2])
        self.n_tokens = math.prod(self.grid)
        self.embed = nn.Conv3d(in_chans, dim, kernel_size=self.patch, stride=self.patch)
        self.register_buffer("pos", sincos_table(self.n_tokens, dim)[None], persistent=False)
        self.encoder, self.enc_norm = _blocks(dim, heads, mlp_ratio, encoder_layers), nn.LayerNorm(dim)
        self.mask_token = nn.Parameter(torch.zeros(1, 1, dim))
        self.decoder, self.dec_norm = _blocks(dim, heads, mlp_ratio, decoder_layers), nn.LayerNorm(dim)
        self.head = nn.Linear(dim, math.prod(self.patch))
        nn.init.normal_(self.mask_token, std=0.02)
        self.apply(self._init)

    @staticmethod
    def _init(m):
        if isinstance(m, nn.Linear):
            nn.init.xavier_uniform_(m.weight)
            if m.bias is not None:
                nn.init.zeros_(m.bias)

    @classmethod
    def from_params(cls, params: dict) -> "RecMAE":
        return cls(**model_config(params))

    def encode(self, x: torch.Tensor, r_patch: float, generator: torch.Generator | None = None,
               ids_keep: torch.Tensor | None = None):
        """x: [B, 2, T, H, W] -> visible tokens h [B, n_keep, D], ids_keep [B, n_keep], dropped [B, N].
        ids_keep [n_keep] (one mask for every sample, sorted) replaces the random draw of ratio r_patch."""
        z = self.embed(x).flatten(2).transpose(1, 2) + self.pos  # [B, N, D], Eq. (pos_enc)
        if ids_keep is None:
            ids_keep, dropped = random_token_mask(z.shape[0], self.n_tokens, r_patch, generator)
        else:
            ids_keep = ids_keep.reshape(1, -1).expand(z.shape[0], -1)
            dropped = torch.ones(z.shape[0], self.n_tokens, dtype=torch.bool).scatter_(1, ids_keep, False)
        ids_keep, dropped = ids_keep.to(z.device), dropped.to(z.device)
        h = torch.gather(z, 1, ids_keep[..., None].expand(-1, -1, z.shape[-1]))
        for blk in self.encoder:
            h = blk(h)
        return self.enc_norm(h), ids_keep, dropped

    def decode(self, h: torch.Tensor, ids_keep: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        """h: [B, n_keep, D] -> patch values [B, N, P_t·P_h·P_w]; mask tokens fill the dropped indices.
        extra [B, N, D]: added to every token with the positions (RecMAE-TPS: the spline's embedding)."""
        b, _, d = h.shape
        full = self.mask_token.to(h.dtype).expand(b, self.n_tokens, d).clone()  # bf16 under autocast
        full.scatter_(1, ids_keep[..., None].expand(-1, -1, d), h)
        full = full + self.pos
        if extra is not None:
            full = full + extra
        for blk in self.decoder:
            full = blk(full)
        return self.head(self.dec_norm(full))

    def forward(self, x: torch.Tensor, r_patch: float, generator: torch.Generator | None = None,
                ids_keep: torch.Tensor | None = None):
        h, ids_keep, dropped = self.encode(x, r_patch, generator, ids_keep)
        return self.decode(h, ids_keep), dropped


def model_config(params: dict) -> dict:
    """The one mapping from parameters to RecMAE's keyword arguments (also the checkpoint's meta["model"])."""
    rm, n = params["recmae"], int(round(params["grid"]["area_m"] / params["grid"]["cell_m"]))
    return {"frames": params["dataset"]["frames_per_slot"], "size": [n, n], "patch": list(rm["patch_size"]),
            "dim": rm["embed_dim"], "encoder_layers": rm["encoder_layers"], "decoder_layers": rm["decoder_layers"],
            "heads": rm["heads"], "mlp_ratio": rm["mlp_ratio"]}
