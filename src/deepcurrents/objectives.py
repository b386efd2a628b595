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
    """

    def __init__(self, metric=None):
        self.metric = metric or EuclideanMetric()

    def __call__(self, field, batch: dict) -> dict[str, torch.Tensor]:
        x, seg = batch["points"], batch["segments"]
        with torch.no_grad():
            alpha = biot_savart(x, seg)
        cs = evaluate_current(field, x, alpha, condition_of(field, batch), create_graph=True)
        density = mass_density(cs.omega, self.metric, batch)
        return {"current": density.mean()}
