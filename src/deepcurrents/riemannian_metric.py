"""The data-dependent background metric of surface reconstruction (§4.2–4.3, eqs. 20, 22, 23).

    B_x = w_x (I − n nᵀ),   n = unit normal of the target Σ at its closest point to x,   (22)
    w_x = exp(−d_Γ(x)² / (2σ²)) for half of the samples, 1 for the other half.            (23)

Which normal: the normal of the *closest face* (libigl's AABB query returns it), not a normal interpolated
from vertex normals. The current that represents the piecewise-linear target is ω ∝ n_face δ_Σ; with face
normals that current has exactly zero cost, so the target mesh is a minimiser of the g-mass. Interpolated
normals would charge every flat face for the difference between its normal and the interpolated one.

Where the closest point of x lies on the boundary of Σ (the mesh's border edges, i.e. on Γ), the metric is
Euclidean, B_x = w_x I, as in the paper's code: beyond the border there is no surface to align with, and
projecting there would let the current leak off the edge at no cost. In the batch this is encoded by a
zero normal (I − 0·0ᵀ = I), so the metric itself has a single formula.

The per-point data (normals, weights) is computed on the CPU by the datamodule (libigl has no GPU path; for
4000 points on a few thousand faces the query takes tens of milliseconds, a few % of a CPU training step).
A GPU closest-point kernel is not provided: with data loading in worker processes the query overlaps the step.
"""

from __future__ import annotations

import torch

from deepcurrents.config.data import PAPER_BOUNDARY_SIGMA, PAPER_BOUNDARY_WEIGHTED_FRACTION
from deepcurrents.current import project_out
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.mesh_ops import closest_points_on_mesh
from deepcurrents.geometry.polyline_distance import closest_point_on_segments

# A closest point closer than this to Γ counts as "on the boundary" (Euclidean metric). The closest point of
# a point beyond a border edge lies on that edge up to float64 rounding (~1e-16 relative); 1e-9 in units of
# a [-0.5, 0.5]³ mesh is far above rounding and far below any edge length.
BOUNDARY_CLOSEST_TOL = 1e-9


def metric_normals(points: torch.Tensor, vertices: torch.Tensor, faces: torch.Tensor, face_normals: torch.Tensor,
                   segments: torch.Tensor, tol: float = BOUNDARY_CLOSEST_TOL) -> tuple[torch.Tensor, torch.Tensor]:
    """The normal n of eq. 22 at each point, zero where the closest point of Σ lies on Γ.

    Args:
        points (N, 3); vertices (V, 3); faces (F, 3); face_normals (F, 3) unit; segments (S, 2, 3) of Γ
        (the mesh's border).
    Returns:
        normals (N, 3) float32 (unit, or 0 for the Euclidean fallback), on_boundary (N,) bool.
    """
    _, face, closest = closest_points_on_mesh(points.numpy(), vertices.numpy(), faces.numpy())
    c = torch.from_numpy(closest)
    d_gamma, _, _ = closest_point_on_segments(c, segments.to(torch.float64))
    on_boundary = d_gamma <= tol
    n = face_normals[torch.from_numpy(face)].to(torch.float32).clone()
    n[on_boundary] = 0.0
    return n, on_boundary


def boundary_weights(points: torch.Tensor, segments: torch.Tensor, sigma: float = PAPER_BOUNDARY_SIGMA
                     ) -> torch.Tensor:
    """w_x = exp(−d_Γ(x)² / (2σ²)) (eq. 23). points (N, 3), segments (S, 2, 3) → (N,)."""
    d, _, _ = closest_point_on_segments(points, segments)
    return torch.exp(-(d * d) / (2 * sigma * sigma))


def sample_weights(points: torch.Tensor, segments: torch.Tensor, weighted_fraction: float = PAPER_BOUNDARY_WEIGHTED_FRACTION,
                   sigma: float = PAPER_BOUNDARY_SIGMA) -> torch.Tensor:
    """w of eq. 23 for a batch of uniform samples: the first ⌊fraction·N⌋ get the Gaussian weight, the rest 1.

    The samples are i.i.d., so taking the first ones is a random half. fraction 0 turns the weighting off.
    """
    n_weighted = round(weighted_fraction * points.shape[0])
    w = torch.ones(points.shape[0], dtype=points.dtype)
    if n_weighted:
        w[:n_weighted] = boundary_weights(points[:n_weighted], segments, sigma)
    return w


class AnisotropicMetric:
    """|B_x ω| = w_x |ω − (n·ω) n| with n, w read from the batch (eq. 22; n = 0 means Euclidean).

    Batch keys: ``metric_normals`` (B, N, 3), ``metric_weights`` (B, N). Missing keys fall back to n = 0 and
    w = 1 (the Euclidean metric), so the same objective runs on data without a target surface.
    """

    def __call__(self, omega: torch.Tensor, batch: dict | None = None) -> torch.Tensor:
        batch = batch or {}
        n = batch.get("metric_normals")
        if n is not None:
            n = n.to(omega)
            omega = project_out(omega, n)
        density = omega.norm(dim=-1)
        w = batch.get("metric_weights")
        return density if w is None else w.to(density) * density

    @staticmethod
    def matrix(normals: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
        """B_x itself, (…, 3, 3), for tests and pictures: w (I − n nᵀ)."""
        eye = torch.eye(3, dtype=normals.dtype, device=normals.device)
        return weights[..., None, None] * (eye - normals[..., :, None] * normals[..., None, :])


class SemicircleMetric:
    """|B_x ω| with B_x = I − n nᵀ, n the unit normal of the upper semicircle {c + R(cos t, sin t), t ∈ [0, π]}
    at the point closest to x; B_x = I where that closest point is an end point (x below the diameter), as
    the 3-D metric is Euclidean where the closest point of Σ lies on Γ.

    Reads the sample points from the batch (``points`` (B, N, 2)); omega (B, N, 2) → density (B, N).
    """

    def __init__(self, center=(0.0, 0.0), radius: float = 0.4):
        if radius <= 0:
            raise ConfigError(f"semicircle radius must be positive, got {radius}")
        self.center, self.radius = tuple(float(c) for c in center), float(radius)

    def normals(self, points: torch.Tensor) -> torch.Tensor:
        """n at each point (zero where the metric is Euclidean). (..., 2) → (..., 2)."""
        r = points - torch.tensor(self.center, dtype=points.dtype, device=points.device)
        norm = r.norm(dim=-1, keepdim=True)
        on_arc = (r[..., 1:] >= 0) & (norm > 0)
        return torch.where(on_arc, r / norm.clamp_min(1e-12), torch.zeros_like(r))

    def __call__(self, omega: torch.Tensor, batch: dict | None = None) -> torch.Tensor:
        n = self.normals(batch["points"]).to(omega)
        return project_out(omega, n).norm(dim=-1)
