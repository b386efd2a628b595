"""The Biot–Savart 1-form α_Γ of closed polygonal curves (DeepCurrents eq. 15).

For a polygon Γ with segments [a_i, b_i] and a point x, with r⁰ = a_i − x, r¹ = b_i − x (vectors *from x
to the vertices*, as in the paper) and t̂ the unit tangent,

    α♯(x) = SCALE · Σ_i (t̂·(r̂¹ − r̂⁰)) (t̂ × r⁰) / |t̂ × r⁰|²,

which is the closed form of ∫_Γ dℓ × (y − x)/|y − x|³. It solves dα = δ_Γ away from nothing but Γ itself,
is divergence-free off Γ, and equals −SCALE·∇Ω, with Ω the solid angle that Γ subtends (see
`tests/test_biot_savart.py` for all three identities checked numerically).

Boundaries are passed as *segments* ``(…, S, 2, 3)`` so that several loops, and batches of shapes with
different numbers of segments, share one code path: padding segments with a == b contribute exactly zero.
"""

from __future__ import annotations

import torch

# The paper scales α by 1e-3 "to better match the normalization of our network weights" (§4.1);
# it only rescales the mass-minimisation problem uniformly.
BIOT_SAVART_SCALE = 1e-3

# Squared perpendicular distance / norm floor. Points on the line of a segment give 0/0 in eq. 15; the
# numerator vanishes there at the same rate, so clamping the denominator returns 0 instead of NaN.
_EPS = 1e-12

# Points per chunk × segments per call bounds the (chunk, S, 3) temporaries; 2**22 entries ≈ 48 MiB fp32
# per temporary, small enough for a laptop and large enough to keep a GPU busy.
DEFAULT_MAX_PAIRS = 2**22


def loops_to_segments(loops: list[torch.Tensor]) -> torch.Tensor:
    """Closed loops → segment endpoints.

    Args:
        loops: list of (V_i, 3) vertex arrays; each loop is closed implicitly (last vertex → first).
    Returns:
        (S, 2, 3) with S = Σ V_i; ``seg[:, 0]`` start and ``seg[:, 1]`` end vertices.
    """
    segs = [torch.stack([v, torch.roll(v, -1, dims=0)], dim=1) for v in loops]
    return torch.cat(segs, dim=0)


def pad_segments(batch: list[torch.Tensor]) -> torch.Tensor:
    """Stack per-shape segment sets of different sizes into (B, S_max, 2, 3), padding with a == b = 0.

    Zero-length segments contribute exactly zero to α (their tangent is the zero vector).
    """
    s_max = max(s.shape[0] for s in batch)
    out = batch[0].new_zeros(len(batch), s_max, 2, 3)
    for i, s in enumerate(batch):
        out[i, : s.shape[0]] = s
    return out


def _biot_savart_block(x: torch.Tensor, seg: torch.Tensor) -> torch.Tensor:
    """Eq. 15 for one block. x: (…, N, 3), seg: (…, S, 2, 3) → (…, N, 3), unscaled."""
    a = seg[..., None, :, 0, :]  # (…, 1, S, 3)
    b = seg[..., None, :, 1, :]
    edge = b - a
    t = edge / edge.norm(dim=-1, keepdim=True).clamp_min(_EPS)
    r0 = a - x[..., :, None, :]  # (…, N, S, 3)  from x to the segment's first vertex
    r1 = b - x[..., :, None, :]
    r0_hat = r0 / r0.norm(dim=-1, keepdim=True).clamp_min(_EPS)
    r1_hat = r1 / r1.norm(dim=-1, keepdim=True).clamp_min(_EPS)
    cross = torch.linalg.cross(t.expand_as(r0), r0, dim=-1)
    d2 = (cross * cross).sum(-1, keepdim=True).clamp_min(_EPS)
    coeff = (t * (r1_hat - r0_hat)).sum(-1, keepdim=True)
    return (coeff * cross / d2).sum(dim=-2)


def biot_savart(
    x: torch.Tensor,
    segments: torch.Tensor,
    scale: float = BIOT_SAVART_SCALE,
    max_pairs: int = DEFAULT_MAX_PAIRS,
) -> torch.Tensor:
    """The Biot–Savart vector field α♯ of closed polygons at points x.

    Args:
        x: (N, 3) or (B, N, 3) query points.
        segments: (S, 2, 3) or (B, S, 2, 3) segment endpoints (see `loops_to_segments`); a batch of
            segment sets pairs with a batch of points.
        scale: overall factor (the paper's 1e-3).
        max_pairs: bound on points × segments evaluated at once (memory is O(max_pairs)).
    Returns:
        α♯ with the shape of x, finite everywhere (0 contribution from points on a segment's line).
    """
    if x.shape[-1] != 3 or segments.shape[-2:] != (2, 3):
        raise ValueError(f"biot_savart expects x (...,N,3) and segments (...,S,2,3); got {tuple(x.shape)}, "
                         f"{tuple(segments.shape)}")
    batch = x.dim() == 3
    if segments.dim() == 4 and not batch:
        raise ValueError("batched segments (B,S,2,3) need batched points (B,N,3)")
    seg = segments.to(x.dtype)
    n_per_item = x.shape[-2]
    s = seg.shape[-3]
    b_items = x.shape[0] if batch else 1
    chunk = max(1, max_pairs // max(1, s * b_items))
    out = []
    for start in range(0, n_per_item, chunk):
        out.append(_biot_savart_block(x[..., start : start + chunk, :], seg))
    return scale * torch.cat(out, dim=-2)
