"""Rigid fits between corresponding point sets: one Kabsch, batched in torch (float64), with a numpy form."""

from __future__ import annotations

import numpy as np
import torch


def kabsch(points: torch.Tensor, template: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The rigid motion taking `template` (n, 3) onto `points` (Bt, n, 3) in least squares, vertex by vertex.

    Returns R (Bt, 3, 3) with det R = +1 and t (Bt, 3) such that points ≈ template @ Rᵀ + t; computed in
    float64 and returned in the points' dtype, without a graph (the loops are data).
    """
    if points.dim() != 3 or template.dim() != 2 or points.shape[1:] != template.shape:
        raise ValueError(f"kabsch needs points (Bt, n, 3) and a template (n, 3) of the same n, got "
                         f"{tuple(points.shape)} and {tuple(template.shape)}")
    with torch.no_grad():
        p, q = points.detach().double(), template.detach().double().to(points.device)
        pc, qc = p.mean(1), q.mean(0)
        h = torch.einsum("ni,bnj->bij", q - qc, p - pc[:, None])  # Σ (T_k − T̄)(P_k − P̄)ᵀ  (Bt, 3, 3)
        u, _, vh = torch.linalg.svd(h)
        d = torch.linalg.det(vh.transpose(-1, -2) @ u.transpose(-1, -2))  # −1 where the best map is a reflection
        fix = torch.diag_embed(torch.stack([torch.ones_like(d), torch.ones_like(d), d], -1))
        r = vh.transpose(-1, -2) @ fix @ u.transpose(-1, -2)
        t = pc - torch.einsum("bij,j->bi", r, qc)
    return r.to(points.dtype), t.to(points.dtype)


def kabsch_rotation(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Proper rotation R (det +1) minimizing sum ||R p_i - q_i||^2 for centered point sets P, Q (n, 3): `kabsch`
    of Q onto the template P, as float64 numpy."""
    r, _ = kabsch(torch.as_tensor(np.asarray(Q), dtype=torch.float64)[None],
                  torch.as_tensor(np.asarray(P), dtype=torch.float64))
    return r[0].numpy()
