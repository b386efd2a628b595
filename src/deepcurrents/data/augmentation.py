"""On-the-fly augmentation of shape-space samples (§5.3): rotate, rescale each loop, skin, shift.

For one mesh with boundary loops Γ_i (vertex indices into V) and harmonic skinning weights W (V, B) whose
columns follow the concatenated loops (identity on boundary rows, rows summing to 1):

    1. each loop is rescaled about its centroid c_i by factors (s₁, s₂) ~ U[0.85, 1.15]² along its two
       principal directions e₁, e₂ (PCA of the loop's vertices; the third direction is left alone;
       `geometry.loops.scale_loop`):
           p' = c + s₁ ((p − c)·e₁) e₁ + s₂ ((p − c)·e₂) e₂ + ((p − c)·e₃) e₃,   D = p' − p   (B, 3)
    2. the loop displacements are carried into the surface:  V' = V + W D
    3. rotation R by Euler angles (x, y, z) ~ U[−10°, 10°]³ about the origin (the box centre)
    4. shift t ~ U[−0.05, 0.05]³, reduced where needed so that the mesh stays inside |x|∞ ≤ max_extent

Steps 1-2 are exact for affine loop maps on a planar mesh (harmonic weights reproduce affine functions), and
identity parameters leave the mesh unchanged (tests/test_shape_space.py). The faces, hence the loops and
their orientation, are untouched (every map here preserves orientation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from deepcurrents.config.data import DEFAULT_MAX_EXTENT, PAPER_LOOP_SCALE, PAPER_ROTATION_DEG, PAPER_SHIFT
from deepcurrents.geometry.loops import scale_loop
from deepcurrents.geometry.rotations import euler_rotation


@dataclass
class AugmentParams:
    """One draw: Euler angles (3,) in radians, loop scale factors (L, 2), shift (3,)."""

    angles: torch.Tensor
    loop_scales: torch.Tensor
    shift: torch.Tensor

    @staticmethod
    def identity(n_loops: int) -> AugmentParams:
        return AugmentParams(torch.zeros(3, dtype=torch.float64), torch.ones(n_loops, 2, dtype=torch.float64),
                             torch.zeros(3, dtype=torch.float64))


def loop_displacements(vertices: torch.Tensor, loops: list[torch.Tensor], loop_scales: torch.Tensor) -> torch.Tensor:
    """D (B, 3): each loop's rescaling as vertex displacements, loops concatenated (the weights' column order)."""
    out = []
    for lp, s in zip(loops, loop_scales):
        p = vertices[lp]
        out.append(scale_loop(p, s) - p)
    return torch.cat(out)


def draw_params(n_loops: int, generator: torch.Generator, rotation_deg: float = PAPER_ROTATION_DEG,
                loop_scale=PAPER_LOOP_SCALE, shift: float = PAPER_SHIFT) -> AugmentParams:
    """Uniform draws in the configured ranges (float64)."""
    def u(lo, hi, *shape):
        return lo + (hi - lo) * torch.rand(*shape, generator=generator, dtype=torch.float64)

    r = math.radians(rotation_deg)
    return AugmentParams(u(-r, r, 3), u(loop_scale[0], loop_scale[1], n_loops, 2), u(-shift, shift, 3))


def augment_vertices(vertices: torch.Tensor, loops: list[torch.Tensor], harmonic_weights: torch.Tensor,
                     params: AugmentParams, max_extent: float = DEFAULT_MAX_EXTENT) -> torch.Tensor:
    """The augmented vertices (V, 3) float64 (see the module docstring for the order of the steps).

    The shift is clamped per axis so that the mesh's bounding box stays inside [−max_extent, max_extent]³;
    a mesh too large for that even unshifted is shrunk about the origin to fit (never with paper ranges on
    meshes prepared into [−0.49, 0.49]³).
    """
    v = vertices.to(torch.float64)
    d = loop_displacements(v, loops, params.loop_scales)
    v = v + harmonic_weights.to(torch.float64) @ d
    v = v @ euler_rotation(params.angles).t()
    extent = float(v.abs().max())
    if extent > max_extent:
        v = v * (max_extent / extent)
    lo, hi = v.min(0).values, v.max(0).values
    t = torch.minimum(torch.maximum(params.shift, -max_extent - lo), max_extent - hi)
    return v + t
