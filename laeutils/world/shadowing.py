"""Spatially and temporally correlated shadowing X_NLOS (Gudmundson model).

Spatial: Cov[X(p), X(q)] = σ² exp(−|p − q| / d_corr) over the receiver grid, sampled exactly by
circulant embedding: the grid is embedded in a periodic torus at least twice its size, the
covariance's eigenvalues on the torus are its 2-D FFT, and one complex FFT of white noise scaled
by √eigenvalues gives two independent exact samples (real and imaginary parts), provided no
eigenvalue is negative; the torus is enlarged until that holds.

Temporal: as a UE moves by Δ metres, its field evolves as the AR(1) process
X_t = a·X_{t−1} + √(1 − a²)·W_t with a = exp(−Δ / d_corr) and W_t a fresh field of the same
covariance, so the marginal variance stays σ² and consecutive frames are coherent.
"""
from __future__ import annotations

import numpy as np
import scipy.fft


def _torus_eigenvalues(shape, cell_m: float, d_corr_m: float, pad: tuple[int, int]) -> np.ndarray:
    m1, m2 = pad
    i1 = np.minimum(np.arange(m1), m1 - np.arange(m1)) * cell_m
    i2 = np.minimum(np.arange(m2), m2 - np.arange(m2)) * cell_m
    dist = np.hypot(i1[:, None], i2[None, :])
    return np.fft.fft2(np.exp(-dist / d_corr_m)).real


class GudmundsonField:
    """Sampler of σ²·exp(−d/d_corr) Gaussian fields on an H×W grid of cell_m cells. Fields: [n, H, W] dB."""

    def __init__(self, shape: tuple[int, int], cell_m: float, sigma_db: float, d_corr_m: float,
                 max_pad_factor: int = 8, workers: int = 1):
        h, w = shape
        for factor in range(2, max_pad_factor + 1):
            pad = (factor * h, factor * w)
            lam = _torus_eigenvalues(shape, cell_m, d_corr_m, pad)
            if lam.min() >= -1e-9 * lam.max():
                break
        else:
            raise ValueError(f"circulant embedding of d_corr_m={d_corr_m} on {shape} cells of {cell_m} m "
                             f"is not non-negative definite up to {max_pad_factor}x padding")
        self.shape, self.pad, self.sigma_db, self.d_corr_m = (h, w), pad, float(sigma_db), float(d_corr_m)
        self.cell_m, self.workers = float(cell_m), int(workers)
        self._scale = np.sqrt(np.clip(lam, 0.0, None) / (pad[0] * pad[1])).astype(np.float32)

    def sample(self, rng: np.random.Generator, n: int, chunk: int = 128) -> np.ndarray:
        """n independent fields with std sigma_db: [n, H, W] float32 (complex64 FFTs)."""
        h, w = self.shape
        out = np.empty((n, h, w), np.float32)
        done = 0
        while done < n:
            k = min(chunk, (n - done + 1) // 2)
            xi = np.empty((k, *self.pad), np.complex64)
            xi.real = rng.standard_normal((k, *self.pad), dtype=np.float32)
            xi.imag = rng.standard_normal((k, *self.pad), dtype=np.float32)
            # 2-D FFT pruned to the H×W corner we keep: rows first, then only W columns
            z = scipy.fft.fft(self._scale * xi, axis=-1, workers=self.workers)[..., :w]
            z = scipy.fft.fft(z, axis=-2, workers=self.workers)[:, :h]
            pair = np.concatenate([z.real, z.imag])[: n - done]
            out[done: done + len(pair)] = pair
            done += len(pair)
        return self.sigma_db * out

    def correlation(self, displacement_m) -> np.ndarray:
        """Gudmundson temporal coefficient a = exp(−Δ/d_corr) for a UE displacement Δ in m."""
        return np.exp(-np.asarray(displacement_m, dtype=float) / self.d_corr_m)

    def evolve(self, field: np.ndarray, displacement_m, rng: np.random.Generator,
               innovation: np.ndarray | None = None) -> np.ndarray:
        """AR(1) step X_t = a·X_{t−1} + √(1−a²)·W_t per field; field [n, H, W], displacement_m [n] in m.

        `innovation` (W_t, [n, H, W]) may be pre-sampled in bulk; otherwise it is drawn from rng.
        """
        a = self.correlation(displacement_m).astype(np.float32).reshape(-1, 1, 1)
        w = self.sample(rng, len(field)) if innovation is None else innovation
        return a * field + np.sqrt(1.0 - a**2) * w

    def walk(self, rng: np.random.Generator, displacement_m: np.ndarray) -> np.ndarray:
        """Fields along n tracks: displacement_m [F-1, n] m between frames -> [F, n, H, W] float32."""
        steps, n = displacement_m.shape
        fields = np.empty((steps + 1, n, *self.shape), np.float32)
        fields[0] = self.sample(rng, n)
        innovations = self.sample(rng, steps * n).reshape(steps, n, *self.shape)
        for t in range(steps):
            fields[t + 1] = self.evolve(fields[t], displacement_m[t], rng, innovations[t])
        return fields


def empirical_correlation(fields: np.ndarray, lags_cells, sigma_db: float | None = None) -> np.ndarray:
    """Correlation of fields [n, H, W] at horizontal and vertical lags (in cells), averaged over both axes.

    Normalised by sigma_db² when given (the model's variance), else by the sample variance.
    """
    var = sigma_db**2 if sigma_db is not None else fields.var()
    out = []
    for k in lags_cells:
        if k == 0:
            out.append((fields**2).mean() / var)
            continue
        cx = (fields[:, :, :-k] * fields[:, :, k:]).mean()
        cy = (fields[:, :-k, :] * fields[:, k:, :]).mean()
        out.append((cx + cy) / 2 / var)
    return np.array(out)
