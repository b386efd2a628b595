"""The boundary form of a planar current between two points (the paper's Figure 1).

In the plane, a curve C from a to b is a 1-current. As a vector field it is ω = scale · ν δ_C (ν the unit
normal of C), and its boundary condition reads curl ω = scale (δ_b − δ_a). The 2-D counterpart of the
Biot–Savart form of eq. 15 is the field of two point vortices of opposite sign:

    α(x) = scale/(2π) · [ J(x − b)/|x − b|² − J(x − a)/|x − a|² ],   J(u, v) = (−v, u),

so α = ∇φ off a cut from a to b, with φ = scale·(θ_b − θ_a)/2π jumping by `scale` across the cut.
"""

from __future__ import annotations

import math

import torch

from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE

# |x − p|² is clamped to this many squared units: α stays finite at the end points (it is ~scale/(2π r)
# there, so at r = 1e-4 it is already ~2 and no sample of U lands closer with any real probability).
POINT_VORTEX_MIN_R2 = 1e-8


def _rot90(u: torch.Tensor) -> torch.Tensor:
    """J(u, v) = (−v, u). (..., 2) → (..., 2)."""
    return torch.stack([-u[..., 1], u[..., 0]], dim=-1)


def point_pair_form(x: torch.Tensor, start: torch.Tensor, end: torch.Tensor,
                    scale: float = BIOT_SAVART_SCALE) -> torch.Tensor:
    """α of the signed point pair δ_end − δ_start (the module docstring's formula).

    Args: x (..., N, 2); start, end (2,) or (..., 2) broadcastable to x's leading dims.
    Returns: α (..., N, 2), finite everywhere.
    """
    def vortex(p):
        r = x - p[..., None, :].to(x)
        return _rot90(r) / (r * r).sum(-1, keepdim=True).clamp_min(POINT_VORTEX_MIN_R2)

    return (scale / (2 * math.pi)) * (vortex(end) - vortex(start))
