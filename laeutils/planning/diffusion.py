"""MADP's actor head (Section IV-B): a conditional DDPM over the move, ε-prediction, T denoising steps.

The noise schedule lives in registered buffers (β_n, α_n = 1 − β_n, ᾱ_n = Π α); training and sampling
are separate methods:

    loss(h, a0)                       Eq. (diffusion_loss): E ‖ε − ε_θ(√ᾱ_n a0 + √(1 − ᾱ_n) ε, h, n)‖²
    sample(h, differentiable=...)     Eq. (denoise_update), n = T … 1, σ_n = √(1 − α_n), then tanh;
                                      no noise at n = 1 unless final_noise (see `DiffusionHead`)

h: [B, D] the state features (the encoder's output); actions [B, A] in [−1, 1].
`differentiable=True` keeps the graph through all T steps, so the actor loss −Q (Eq. actor_loss)
reaches every step; `False` samples under no_grad (acting, target actions).
"""
from __future__ import annotations

import math

import torch
from torch import nn


def linear_beta_schedule(steps: int, beta_min: float = 0.1, beta_max: float = 2.0) -> torch.Tensor:
    """Diffusion-QL's variance-preserving schedule for few steps: β_n = 1 − exp(−b_min/T − (b_max − b_min)(2n − 1)/(2T²)),
    so ᾱ_T = exp(−(b_min + b_max) / 2). -> [T], n = 1..T.

    The paper does not state its schedule (ours). Diffusion-QL uses b_max = 10 with a clipped-x_0 sampler;
    with the paper's Eq. (denoise_update) and a final tanh that makes ᾱ_T ≈ 0.006, the pre-tanh action
    ≈ 12·x_T saturates and −Q passes no gradient (measured on the toy task of tests/test_madp.py: the
    actor sticks at a corner). b_max = 2 (ᾱ_T ≈ 0.35) learns that task."""
    n = torch.arange(1, steps + 1, dtype=torch.float64)
    alpha = torch.exp(-beta_min / steps - 0.5 * (beta_max - beta_min) * (2 * n - 1) / steps**2)
    return (1 - alpha).float()


def step_embedding(n: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal embedding of the denoising step n [B] -> [B, dim] (as Eq. sinusoid, base 10000)."""
    half = dim // 2
    freq = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32) / max(1, half))
    ang = n.float()[:, None] * freq[None]
    return torch.cat([torch.sin(ang), torch.cos(ang)], dim=1)


class DiffusionHead(nn.Module):
    """ε_θ(x_n, h, n): an MLP on (noisy action, state features, step embedding). forward -> ε̂ [B, A].

    final_noise: add σ_1 z at the last step too, as the paper's Eq. (denoise_update) reads literally. Off by
    default, as in DDPM and Diffusion-QL: with T = 6 steps σ_1 ≈ 0.3 would make every action noisy
    (measured on the toy task of tests/test_madp.py: the actor saturates at the edges and does not learn)."""

    def __init__(self, *, feature_dim: int, action_dim: int, steps: int, hidden: int, beta_min: float = 0.1,
                 beta_max: float = 2.0, final_noise: bool = False):
        super().__init__()
        self.final_noise = final_noise
        if steps < 1:
            raise ValueError(f"steps={steps} must be >= 1 denoising steps")
        self.action_dim, self.steps, self.t_dim = action_dim, steps, 16
        betas = linear_beta_schedule(steps, beta_min, beta_max)
        self.register_buffer("betas", betas)
        self.register_buffer("alphas", 1 - betas)
        self.register_buffer("alpha_bars", torch.cumprod(1 - betas, dim=0))
        self.net = nn.Sequential(nn.Linear(action_dim + feature_dim + self.t_dim, hidden), nn.Mish(),
                                 nn.Linear(hidden, hidden), nn.Mish(), nn.Linear(hidden, action_dim))

    def forward(self, x: torch.Tensor, h: torch.Tensor, n: torch.Tensor) -> torch.Tensor:
        """x [B, A] noisy actions, h [B, D], n [B] steps in 1..T -> ε̂ [B, A]."""
        return self.net(torch.cat([x, h, step_embedding(n, self.t_dim)], dim=1))

    def reverse_step(self, x: torch.Tensor, h: torch.Tensor, n: int, z: torch.Tensor) -> torch.Tensor:
        """Eq. (denoise_update): x_{n−1} = (x_n − (1 − α_n)/√(1 − ᾱ_n) · ε_θ(x_n, h, n)) / √α_n + σ_n z,
        σ_n = √(1 − α_n); at n = 1 the noise is added only with final_noise."""
        a, ab = self.alphas[n - 1], self.alpha_bars[n - 1]
        eps = self(x, h, torch.full((len(x),), n, dtype=torch.long))
        mean = (x - (1 - a) / torch.sqrt(1 - ab) * eps) / torch.sqrt(a)
        return mean + torch.sqrt(1 - a) * z if (n > 1 or self.final_noise) else mean

    def sample_pretanh(self, h: torch.Tensor, differentiable: bool,
                       generator: torch.Generator | None = None) -> torch.Tensor:
        """x_0 [B, A] before the tanh: x_T ~ N(0, I), T reverse steps. differentiable: keep the graph."""
        with torch.set_grad_enabled(differentiable and torch.is_grad_enabled()):
            x = torch.randn(len(h), self.action_dim, generator=generator)
            for n in range(self.steps, 0, -1):
                x = self.reverse_step(x, h, n, torch.randn(x.shape, generator=generator))
            return x

    def sample(self, h: torch.Tensor, differentiable: bool, generator: torch.Generator | None = None) -> torch.Tensor:
        """Actions [B, A] in [−1, 1]: tanh of `sample_pretanh`."""
        return torch.tanh(self.sample_pretanh(h, differentiable, generator))

    def loss(self, h: torch.Tensor, a0: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """Eq. (diffusion_loss) on actions a0 [B, A] in [−1, 1] (the behaviour-cloning term of Diffusion-QL).
        a0 is mapped through atanh (clipped) so that sample()'s tanh inverts it."""
        x0 = torch.atanh(a0.clamp(-0.999, 0.999))
        n = torch.randint(1, self.steps + 1, (len(a0),), generator=generator)
        eps = torch.randn(x0.shape, generator=generator)
        ab = self.alpha_bars[n - 1][:, None]
        return ((self(torch.sqrt(ab) * x0 + torch.sqrt(1 - ab) * eps, h, n) - eps) ** 2).mean()
