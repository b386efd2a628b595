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
# fp32 values per point–segment pair alive at once in one block, from measured peaks of one evaluation with
# S = 2·10⁷ segments (one point per block): fused 19, reference 29.
PAIR_COPIES = 30


def biot_savart_peak_bytes(num_segments: int, max_pairs: int = DEFAULT_MAX_PAIRS) -> int:
    """Estimated peak bytes of one `biot_savart` call over `num_segments` segments: a block holds at least one
    point, so beyond `max_pairs` segments the temporaries grow with S alone (PAIR_COPIES fp32 planes)."""
    return PAIR_COPIES * 4 * max(int(num_segments), max_pairs)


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


def _biot_savart_block_fused(x: torch.Tensor, seg: torch.Tensor) -> torch.Tensor:
    """Eq. 15 for one block with one scalar weight per point–segment pair (the fast form; same math).

    With r⁰ = a − x, r¹ = b − x and c = r⁰ × r¹, each segment contributes −k c with
        k = (|r⁰| + |r¹|) / (|r⁰||r¹| (|r⁰||r¹| + r⁰·r¹)),
    from |c|² = (|r⁰||r¹| − r⁰·r¹)(|r⁰||r¹| + r⁰·r¹). Where r⁰·r¹ < 0 (x beside the segment, where that sum
    cancels) the second factor is taken as |c|² / (|r⁰||r¹| − r⁰·r¹), so fp32 keeps the reference form's
    accuracy near Γ. All per-pair work is on separate (…, N, S) coordinate planes (contiguous, vectorised
    over pairs rather than over the 3 components) and nothing is normalised per pair. k = 0 on a segment
    itself, where the reference form returns 0 too.
    x: (…, N, 3), seg: (…, S, 2, 3) → (…, N, 3), unscaled.
    """
    a, b = seg[..., :, 0, :], seg[..., :, 1, :]  # (…, S, 3)
    r0 = [a[..., None, :, i] - x[..., :, i, None] for i in range(3)]  # 3 × (…, N, S)
    r1 = [b[..., None, :, i] - x[..., :, i, None] for i in range(3)]
    n0 = torch.sqrt(r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2])
    n1 = torch.sqrt(r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2])
    n01 = n0 * n1
    dot = r0[0] * r1[0] + r0[1] * r1[1] + r0[2] * r1[2]
    c = [r0[1] * r1[2] - r0[2] * r1[1], r0[2] * r1[0] - r0[0] * r1[2], r0[0] * r1[1] - r0[1] * r1[0]]
    c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    n01_plus_dot = torch.where(dot < 0, c2 / (n01 - dot).clamp_min(_EPS), n01 + dot)
    denom = n01 * n01_plus_dot
    k = torch.where(denom > _EPS * _EPS, (n0 + n1) / denom.clamp_min(_EPS * _EPS), torch.zeros_like(denom))
    return -torch.stack([(k * ci).sum(-1) for ci in c], dim=-1)


# Implementations of eq. 15: "reference" is the formula as written (unit tangent, normalised r̂⁰, r̂¹), kept as
# the baseline; "fused" is the same field with one scalar weight per pair (3-4x faster on the CPU, as accurate).
BIOT_SAVART_METHODS = {"reference": _biot_savart_block, "fused": _biot_savart_block_fused}


def biot_savart(
    x: torch.Tensor,
    segments: torch.Tensor,
    scale: float = BIOT_SAVART_SCALE,
    max_pairs: int = DEFAULT_MAX_PAIRS,
    method: str = "fused",
) -> torch.Tensor:
    """The Biot–Savart vector field α♯ of closed polygons at points x.

    Args:
        x: (N, 3) or (B, N, 3) query points.
        segments: (S, 2, 3) or (B, S, 2, 3) segment endpoints (see `loops_to_segments`); a batch of
            segment sets pairs with a batch of points.
        scale: overall factor (the paper's 1e-3).
        max_pairs: bound on points × segments evaluated at once (memory is O(max_pairs)).
        method: "reference" or "fused" (see `BIOT_SAVART_METHODS`).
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
    if method not in BIOT_SAVART_METHODS:
        raise ValueError(f"unknown Biot–Savart method {method!r}; known: {', '.join(BIOT_SAVART_METHODS)}")
    block = BIOT_SAVART_METHODS[method]
    out = []
    for start in range(0, n_per_item, chunk):
        out.append(block(x[..., start : start + chunk, :], seg))
    return scale * torch.cat(out, dim=-2)
