"""Closest points on polygonal curves (used for trimming meshes at Γ and for boundary weighting, eq. 23)."""

from __future__ import annotations

import torch

# Bound on points × segments per block, as for the Biot–Savart field.
_MAX_PAIRS = 2**22


def closest_point_on_segments(x: torch.Tensor, segments: torch.Tensor, max_pairs: int = _MAX_PAIRS
                              ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Euclidean closest point of each x on a set of segments.

    Args:
        x: (N, 3) points; segments: (S, 2, 3).
    Returns:
        dist (N,), closest point (N, 3), index of the closest segment (N,) (long).
    """
    a, b = segments[:, 0].to(x.dtype), segments[:, 1].to(x.dtype)
    e = b - a
    ee = (e * e).sum(-1).clamp_min(1e-30)
    chunk = max(1, max_pairs // max(1, segments.shape[0]))
    dists, points, idx = [], [], []
    for s in range(0, x.shape[0], chunk):
        xc = x[s : s + chunk]
        t = (((xc[:, None] - a[None]) * e[None]).sum(-1) / ee).clamp(0, 1)  # (n, S)
        p = a[None] + t[..., None] * e[None]
        d2 = ((xc[:, None] - p) ** 2).sum(-1)
        m, j = d2.min(1)
        dists.append(m.sqrt())
        points.append(p[torch.arange(len(xc), device=x.device), j])
        idx.append(j)
    return torch.cat(dists), torch.cat(points), torch.cat(idx)
