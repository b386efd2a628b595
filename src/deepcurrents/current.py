"""The current ω = ∇f_θ + α_Γ and its (possibly data-dependent) mass norm E|B_x ω| (eqs. 14, 16, 20, 21).

Everything here is the straightforward autograd formulation: ∇f by `torch.autograd.grad` with
``create_graph`` while training, so that the parameter gradient of the mass flows through ∇f.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE


@dataclass
class CurrentSample:
    """f, ∇f, α and ω = ∇f + α at a set of points. Shapes: f (..., N); grad_f, alpha, omega (..., N, 3)."""

    f: torch.Tensor
    grad_f: torch.Tensor
    alpha: torch.Tensor
    omega: torch.Tensor


def evaluate_current(field, x: torch.Tensor, alpha: torch.Tensor, condition: torch.Tensor | None = None,
                     create_graph: bool = True) -> CurrentSample:
    """ω = ∇_x f_θ(x) + α(x) by autograd, or by the field's explicit input gradient where it has one.

    Args:
        field: callable (x, condition) → f with f of shape x.shape[:-1].
        x: (..., N, 3) points (need not require grad; a detached copy is made).
        alpha: (..., N, 3) α♯(x) (precomputed: it does not depend on θ).
        create_graph: keep the graph of ∇f (needed to train through ∇f; off for evaluation).
    """
    if getattr(field, "has_explicit_grad", False):  # fast path: no double backward (fast_current.py)
        f, grad_f = field.value_and_input_grad(x.detach(), condition, create_graph)
        return CurrentSample(f, grad_f, alpha, grad_f + alpha)
    with torch.enable_grad():
        x = x.detach().requires_grad_(True)
        f = field(x, condition)
        (grad_f,) = torch.autograd.grad(f.sum(), x, create_graph=create_graph)
    if not create_graph:
        f, grad_f = f.detach(), grad_f.detach()
    return CurrentSample(f, grad_f, alpha, grad_f + alpha)


def field_device_dtype(field) -> tuple[torch.device, torch.dtype]:
    """Where a field computes: its first parameter's device and dtype (CPU float32 for a field without any)."""
    p = next(iter(field.parameters()), None) if hasattr(field, "parameters") else None
    return (p.device, p.dtype) if p is not None else (torch.device("cpu"), torch.float32)


def point_field(field, condition: torch.Tensor | None):
    """`field` as a callable (x (n, 3), condition) → f (n,): a conditioned (shape-space) field takes a batch of
    point sets, so its points are given as (1, n, 3)."""
    return field if condition is None else (lambda x, c: field(x[None], c)[0])


def current_in_chunks(field, x: torch.Tensor, alpha_fn, condition: torch.Tensor | None = None,
                      chunk: int = 32768) -> CurrentSample:
    """`evaluate_current` at points x (n, 3), `chunk` points per pass, without a training graph (evaluation).

    alpha_fn: x (m, 3) → α♯(x) (m, 3), e.g. ``lambda x: biot_savart(x, segments)``; a conditioned field is
    called per `point_field`. Returns f (n,), grad_f, alpha, omega (n, 3), in the field's dtype.
    """
    if len(x) == 0:
        empty = x.new_zeros(0, 3)
        return CurrentSample(x.new_zeros(0), empty, empty, empty)
    fn = point_field(field, condition)
    parts = [evaluate_current(fn, xc, alpha_fn(xc), condition, create_graph=False) for xc in x.split(chunk)]
    return CurrentSample(*(torch.cat([getattr(p, k) for p in parts]) for k in ("f", "grad_f", "alpha", "omega")))


class EuclideanMetric:
    """B_x = I: the mass density is |ω(x)| (minimal surfaces, §5.1), times the batch's per-point weights
    ``metric_weights`` (..., N) where it has them (importance sampling, `deepcurrents.data.importance`)."""

    def __call__(self, omega: torch.Tensor, batch: dict | None = None) -> torch.Tensor:
        """omega (..., N, 3) → pointwise density (..., N)."""
        density = omega.norm(dim=-1)
        w = (batch or {}).get("metric_weights")
        return density if w is None else w.to(density) * density


def project_out(omega: torch.Tensor, n: torch.Tensor) -> torch.Tensor:
    """(I − n nᵀ) ω: ω without its component along the unit normals n (both (..., N, d)); the projection of
    eq. 22 that every data-dependent metric applies."""
    return omega - (omega * n).sum(-1, keepdim=True) * n


def mass_density(omega: torch.Tensor, metric=None, batch: dict | None = None) -> torch.Tensor:
    """|B_x ω(x)| per point, (..., N)."""
    return (metric or EuclideanMetric())(omega, batch)


def mass_to_area(mean_density: float, domain_volume: float, scale: float = BIOT_SAVART_SCALE) -> float:
    """Area of the surface a current represents: A = vol(U)·E|ω| / (4π·scale).

    A converged current is ω = 4π·scale·n δ_Σ (the jump of the solid angle across Σ is 4π), so its
    mass ∫|ω| = 4π·scale·area(Σ). Before convergence this is an upper bound on the area of the
    minimal surface.
    """
    return domain_volume * mean_density / (4 * math.pi * scale)
