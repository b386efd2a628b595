"""A headless volume renderer of a current: density |ω|, colour from ω's direction (the paper's renders).

The current is sampled once on a grid over U; each view then resamples the grid along orthographic rays
(trilinear, `torch.nn.functional.grid_sample`) and composites front to back with emission–absorption:

    opacity of a ray step = 1 − exp(−gain · |ω|/|ω|_ref · Δs / Δs_ref),   colour = (1 + ω/|ω|)/2,

so a converged current (|ω| concentrated on Σ) renders as a thin coloured sheet, coloured like the mesh
renders (RGB = (1 + n)/2 of the oriented normal), and an unconverged one as a haze. |ω|_ref is a high
percentile of |ω| on the grid, so the picture does not depend on the current's overall scale.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import torch
import torch.nn.functional as F

from deepcurrents.current import current_in_chunks
from deepcurrents.render import DEFAULT_VIEWS, save_figure

# |ω|_ref: this percentile of |ω| over the grid (the sheet occupies a few % of the cells).
REFERENCE_PERCENTILE = 99.0
# Opacity gain per reference density and per grid cell travelled: a ray crossing the sheet once at its peak
# density saturates to ~1 − e^{−gain}.
OPACITY_GAIN = 1.5
# Background of the rendered images (white, like the mesh renders).
BACKGROUND = 1.0


def sample_current_grid(field, alpha_fn, resolution: int = 96, domain=(-1.0, 1.0), condition=None,
                        chunk: int = 32768) -> torch.Tensor:
    """ω = ∇f + α on a cell-centred grid of U. Returns (R, R, R, 3) float32 indexed [z, y, x].

    Args: field (x (n, 3), condition) → (n,) (a conditioned field gets x as (1, n, 3)); alpha_fn x (n, 3) → (n, 3).
    """
    lo, hi = domain
    c = lo + (hi - lo) * (torch.arange(resolution, dtype=torch.float32) + 0.5) / resolution
    zz, yy, xx = torch.meshgrid(c, c, c, indexing="ij")
    pts = torch.stack([xx, yy, zz], -1).reshape(-1, 3)
    omega = current_in_chunks(field, pts, alpha_fn, condition, chunk).omega.float()
    return omega.reshape(resolution, resolution, resolution, 3)


def _camera(elev: float, azim: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit view direction (towards the viewer), right and up vectors, matching matplotlib's 3-D views."""
    e, a = math.radians(elev), math.radians(azim)
    towards = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([-math.sin(a), math.cos(a), 0.0])
    up = np.cross(towards, right)
    return towards, right, up


def render_view(omega: torch.Tensor, view=(25, -60), image_size: int = 256, samples: int = 192) -> np.ndarray:
    """One orthographic view of a current grid (R, R, R, 3) [z, y, x] over U. Returns RGB (H, W, 3) in [0, 1]."""
    density = omega.norm(dim=-1)
    ref = torch.quantile(density.flatten()[:: max(1, density.numel() // 2_000_000)], REFERENCE_PERCENTILE / 100)
    ref = float(ref) if ref > 0 else 1.0
    rho = density[..., None] / ref
    colour = 0.5 * (1 + omega / density[..., None].clamp_min(1e-12))
    # Density-weighted colour is what is interpolated (then divided by the interpolated density), so that empty
    # cells (no direction) do not blend grey into the sheet's colour.
    volume = torch.cat([rho, rho * colour], -1).permute(3, 0, 1, 2)[None]  # (1, 4, D, H, W)
    towards, right, up = (torch.tensor(v, dtype=torch.float32) for v in _camera(*view))
    half = math.sqrt(3.0)  # rays cover the cube's circumscribed square, front to back over its diagonal
    u = torch.linspace(-half, half, image_size)
    t = torch.linspace(half, -half, samples)  # from the viewer into the scene
    uu, vv = torch.meshgrid(u, -u, indexing="xy")  # image rows run top to bottom
    pts = (uu[..., None, None] * right + vv[..., None, None] * up + t[:, None] * towards)  # (H, W, K, 3)
    grid = pts[None]  # normalised coordinates of U = [-1, 1]³: (x, y, z) ↔ (W, H, D)
    vals = F.grid_sample(volume, grid, mode="bilinear", padding_mode="zeros", align_corners=False)[0]  # (4,H,W,K)
    step_cells = (2 * half / (samples - 1)) / (2.0 / omega.shape[0])
    alpha = 1 - torch.exp(-OPACITY_GAIN * vals[0] * step_cells)
    trans = torch.cumprod(torch.cat([torch.ones_like(alpha[..., :1]), 1 - alpha[..., :-1]], -1), -1)
    w = alpha * trans
    colour = vals[1:] / vals[:1].clamp_min(1e-12)
    rgb = (w[None] * colour).sum(-1) + BACKGROUND * (1 - w.sum(-1))[None]
    return rgb.permute(1, 2, 0).clamp(0, 1).numpy()


def render_current_volume(path, omega: torch.Tensor, views=DEFAULT_VIEWS, title: str = "",
                          image_size: int = 256) -> Path:
    """Write a PNG with one volume-rendered view per entry of `views` ((elev, azim) pairs)."""
    fig, axes = plt.subplots(1, len(views), figsize=(3.2 * len(views), 3.4), squeeze=False)
    for ax, view in zip(axes[0], views):
        ax.imshow(render_view(omega, view, image_size))
        ax.set_title(f"elev {view[0]}°, azim {view[1]}°", fontsize=8)
        ax.axis("off")
    return save_figure(fig, path, title=title)
