"""Training objectives: named loss terms computed from a batch, shared by every application.

An objective maps (field, batch) → {term name: scalar tensor}; the LightningModule sums the weighted
terms. Minimal surfaces use the current loss alone (eq. 21 with B_x = I); reconstruction and shape spaces
add a data-dependent metric, boundary weighting and the surface loss on top of the same code path.

Batch keys (B shapes, N points, S segments):
    points   (B, N, 3)    samples in U for the current loss
    segments (B, S, 2, 3) boundary segments of each shape (padded with zero-length segments)
    condition (B, C)      optional code for conditioned fields (computed by the field from the batch)
"""

from __future__ import annotations

import torch

from deepcurrents.current import EuclideanMetric, evaluate_current, mass_density
from deepcurrents.geometry.biot_savart import biot_savart


def condition_of(field, batch: dict) -> torch.Tensor | None:
    """The conditioning code of a batch, if the field is conditioned (shape spaces), else None."""
    encode = getattr(field, "encode_condition", None)
    return encode(batch) if encode is not None else None


class CurrentObjective:
    """L_curr = E_x |B_x(∇f(x) + α_Γ(x))| (eq. 21), with a pluggable pointwise metric.

    Args:
        metric: callable (omega (B,N,3), batch) → (B,N) densities; Euclidean by default.
        biot_savart_method: "fused" (fast) or "reference" (eq. 15 as written; the benchmark's baseline).
    """

    def __init__(self, metric=None, biot_savart_method: str = "fused"):
        self.metric = metric or EuclideanMetric()
        self.biot_savart_method = biot_savart_method

    def boundary_form(self, batch: dict) -> torch.Tensor:
        """α♯ at the batch's points (B, N, 3): the Biot–Savart form of its segments (eq. 15)."""
        return biot_savart(batch["points"], batch["segments"], method=self.biot_savart_method)

    def __call__(self, field, batch: dict) -> dict[str, torch.Tensor]:
        x = batch["points"]
        with torch.no_grad():
            alpha = self.boundary_form(batch)
        cs = evaluate_current(field, x, alpha, condition_of(field, batch), create_graph=True)
        density = mass_density(cs.omega, self.metric, batch)
        return {"current": density.mean()}


# The surface loss of eq. 24: the margin δ that f must drop by across Σ, and the range of the offset ε.
# A converged current jumps by 4π·scale ≈ 0.0126 across Σ (scale 1e-3), so δ = 0.01 is reachable.
PAPER_SURFACE_MARGIN = 0.01
PAPER_SURFACE_EPS_RANGE = (0.0199, 0.0201)


def surface_hinge(field, points: torch.Tensor, normals: torch.Tensor, eps: torch.Tensor,
                  margin: float = PAPER_SURFACE_MARGIN, condition: torch.Tensor | None = None) -> torch.Tensor:
    """(δ − f(x − εn) + f(x + εn))⁺ per point (eq. 24): zero where f drops by at least δ along n.

    Orientation: with α of eq. 15 (r from x to the vertices) a loop gives a current ω pointing *against* the
    right-hand (Stokes) normal of the loop, i.e. f decreases along the normal of faces oriented like the
    loops (data_prep's convention). So n here is the face normal as stored, unflipped
    (`tests/test_reconstruction.py` checks this against the exact current of a disk).
    Shapes: points, normals (B, M, 3); eps (B, M) → (B, M).
    """
    offset = eps[..., None] * normals
    x = torch.cat([points - offset, points + offset], dim=-2)
    f = field(x, condition)
    m = points.shape[-2]
    f_minus, f_plus = f[..., :m], f[..., m:]
    return torch.relu(margin - f_minus + f_plus)


class ReconstructionObjective(CurrentObjective):
    """Surface reconstruction (§4.3): L_curr with the anisotropic metric B_x (eq. 22) + L_surf (eq. 24).

    The current term is `CurrentObjective`'s, with the metric reading per-point normals and boundary weights
    from the batch (`deepcurrents.riemannian_metric.AnisotropicMetric`; the datamodule computes them).

    Args:
        metric: pointwise metric; the anisotropic metric by default.
        surface_loss: add the ``surface`` term (off for the "no surface loss" ablation of §5.4).
        margin: δ of eq. 24.
    Extra batch keys: surface_points (B, M, 3), surface_normals (B, M, 3) oriented like the loops,
    surface_eps (B, M) (ε ~ U[0.0199, 0.0201], drawn by the datamodule).
    """

    def __init__(self, metric=None, surface_loss: bool = True, margin: float = PAPER_SURFACE_MARGIN):
        if metric is None:
            from deepcurrents.riemannian_metric import AnisotropicMetric

            metric = AnisotropicMetric()
        super().__init__(metric)
        self.surface_loss, self.margin = surface_loss, margin

    def __call__(self, field, batch: dict) -> dict[str, torch.Tensor]:
        terms = super().__call__(field, batch)
        if self.surface_loss:
            hinge = surface_hinge(field, batch["surface_points"], batch["surface_normals"], batch["surface_eps"],
                                  self.margin, condition_of(field, batch))
            terms["surface"] = hinge.mean()
        return terms
