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

import math

import torch

from deepcurrents.config.objective import PAPER_SURFACE_MARGIN
from deepcurrents.config.objective import ReconstructionObjective as ReconstructionSettings
from deepcurrents.config.objective import ShapeSpaceObjective as ShapeSpaceSettings
from deepcurrents.current import EuclideanMetric, evaluate_current, mass_density
from deepcurrents.geometry.biot_savart import biot_savart, loops_to_segments
from deepcurrents.geometry.point_pair import point_pair_form
from deepcurrents.riemannian_metric import AnisotropicMetric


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


# The defaults of the objectives with settings (config.objective: each written there once; the surface loss's
# offsets ε are the data's, config.data.PAPER_SURFACE_EPS_RANGE).
_R, _S = ReconstructionSettings(), ShapeSpaceSettings()


def surface_hinge(field, points: torch.Tensor, normals: torch.Tensor, eps: torch.Tensor,
                  margin: float = PAPER_SURFACE_MARGIN, condition: torch.Tensor | None = None,
                  screen: bool = True) -> torch.Tensor:
    """(δ − f(x − εn) + f(x + εn))⁺ per point (eq. 24): zero where f drops by at least δ along n.

    Orientation: with α of eq. 15 (r from x to the vertices) a loop gives a current ω pointing *against* the
    right-hand (Stokes) normal of the loop, i.e. f decreases along the normal of faces oriented like the
    loops (data_prep's convention). So n here is the face normal as stored, unflipped
    (`tests/test_reconstruction.py` checks this against the exact current of a disk).

    With gradients on and `screen`, the hinge is first evaluated without a graph; only the points where it
    is active (positive, where its gradient is not zero) are evaluated again with one (`_active_hinge`).
    Value and gradient are the same as differentiating every point; a trained surface leaves few points
    active (≈ 8 % after 600 reconstruction steps), so the backward and the saved activations shrink with
    it. Without `screen` every point is evaluated once with a graph (cheaper while most are active).
    Shapes: points, normals (B, M, 3) or (M, 3); eps (B, M) or (M,); condition (B, C) or None → eps's shape.
    """
    if points.dim() == 2 and condition is not None:  # unbatched points of one conditioned shape: one item
        return surface_hinge(field, points[None], normals[None], eps[None], margin, condition, screen)[0]
    offset = eps[..., None] * normals
    m = points.shape[-2]
    x = torch.cat([points - offset, points + offset], dim=-2)
    screen = screen and torch.is_grad_enabled()
    if screen:
        with torch.no_grad():
            f = _chunked(field, x, condition)
    else:  # one evaluation, with a graph if gradients are on
        f = field(x, condition)
    gap = margin - f[..., :m] + f[..., m:]
    if not screen:
        return torch.relu(gap)
    # NaN counts as active, so that it reaches the loss (and the non-finite guard) as in the dense form
    return _active_hinge(field, points, offset, ~(gap <= 0), margin, condition)


# Points per no-grad evaluation of the hinge's first pass (all items of a batch together): its features
# (points × 2048 floats) stay at 64 MiB instead of growing with the batch; nothing is saved for a backward.
SCREEN_CHUNK_POINTS = 8192


def _chunked(field, x: torch.Tensor, condition: torch.Tensor | None) -> torch.Tensor:
    """field(x, condition) in slices along the point axis. x (..., N, 3) → (..., N)."""
    items = math.prod(x.shape[:-2])
    step = max(1, SCREEN_CHUNK_POINTS // max(items, 1))
    n = x.shape[-2]
    if n <= step:
        return field(x, condition)
    return torch.cat([field(x[..., i : i + step, :], condition) for i in range(0, n, step)], dim=-1)


def _active_hinge(field, points: torch.Tensor, offset: torch.Tensor, active: torch.Tensor, margin: float,
                  condition: torch.Tensor | None) -> torch.Tensor:
    """The hinge with a graph at the `active` points (A of them) and exact zeros elsewhere.

    The active pairs x ∓ εn are evaluated as A items of 2 points each, so that a conditioned field gets each
    point's own condition (its item's row; a (1, C) condition is shared by every item). Shapes: points,
    offset (B, M, 3) or, without a condition, (M, 3); active (B, M) or (M,) → active's shape.
    (Each active pair repeats its item's condition product W₁ᶜ c, about C / (C + 2m) of its first layer.)
    """
    idx = active.nonzero(as_tuple=True)
    p, o = points[idx], offset[idx]  # (A, 3)
    pairs = torch.stack([p - o, p + o], dim=-2)  # (A, 2, 3)
    cond = None
    if condition is not None:
        cond = condition.expand(points.shape[0], -1)[idx[0]]
    f = field(pairs, cond)  # (A, 2)
    hinge = torch.relu(margin - f[:, 0] + f[:, 1])
    return torch.zeros(active.shape, dtype=hinge.dtype, device=hinge.device).index_put(idx, hinge)


# Screening the hinge costs one graph-free forward over every point and saves a forward + backward (≈ 3
# forwards) per inactive point: worth it while fewer than 2/3 of the points are active.
SCREEN_BELOW_ACTIVE_SHARE = 2 / 3


class ReconstructionObjective(CurrentObjective):
    """Surface reconstruction (§4.3): L_curr with the anisotropic metric B_x (eq. 22) + L_surf (eq. 24).

    The current term is `CurrentObjective`'s, with the metric reading per-point normals and boundary weights
    from the batch (`deepcurrents.riemannian_metric.AnisotropicMetric`; the datamodule computes them).

    Args:
        metric: pointwise metric; the anisotropic metric by default.
        surface_loss: add the ``surface`` term (off for the "no surface loss" ablation of §5.4).
        margin: δ of eq. 24.
    Extra batch keys: surface_points (B, M, 3), surface_normals (B, M, 3) oriented like the loops,
    surface_eps (B, M) (ε ~ U[0.0199, 0.0201], drawn by the datamodule), optionally surface_weights (B, M).
    """

    def __init__(self, metric=None, surface_loss: bool = _R.surface_loss, margin: float = _R.margin):
        if metric is None:
            metric = AnisotropicMetric()
        super().__init__(metric)
        self.surface_loss, self.margin = surface_loss, margin
        self.active_share = 1.0  # of the last step's hinges (all active at the start of training)

    def __call__(self, field, batch: dict) -> dict[str, torch.Tensor]:
        terms = super().__call__(field, batch)
        if self.surface_loss:
            hinge = surface_hinge(field, batch["surface_points"], batch["surface_normals"], batch["surface_eps"],
                                  self.margin, condition_of(field, batch),
                                  screen=self.active_share < SCREEN_BELOW_ACTIVE_SHARE)
            self.active_share = float((hinge.detach() > 0).float().mean())
            w = batch.get("surface_weights")  # importance weights of the surface points (`BendSurfaceSampler`)
            terms["surface"] = hinge.mean() if w is None else (w.to(hinge) * hinge).mean()
        return terms

    def state_dict(self) -> dict:
        """What a resumed run needs to evaluate the next step exactly as an uninterrupted one would."""
        return {"active_share": self.active_share}

    def load_state_dict(self, state: dict) -> None:
        self.active_share = float(state["active_share"])


def interpolant_mass(field, batch: dict, biot_savart_method: str = "fused") -> torch.Tensor:
    """E_x |∇f(x | c_mix) + α_{Γ_mix}(x)| at the batch's interpolants (Euclidean, x uniform in U).

    Each item i is mixed with its partner j = mix_partner[i] at λ = mix_weight[i]: code (1 − λ) z_i + λ z_j and
    loops (1 − λ) Γ_i + λ Γ_j vertex by vertex (loop k is the same anatomical boundary in every mesh of a
    category), whose segments give α. The data term does not see these shapes; this one asks each of them to be
    a minimal, sharp sheet spanning its loops (the paper's §6 future work). Batch keys: shape_index (Bt,),
    loops [(Bt, b_k, 3)], mix_partner (Bt,), mix_weight (Bt,), mix_points (Bt, P, 3). Returns a scalar.
    """

    j, lam = batch["mix_partner"], batch["mix_weight"]
    codes = batch.get("codes")
    if codes is None:
        codes = field.codes(batch["shape_index"])
    w = lam.to(codes.dtype)[:, None]
    mixed_codes = (1 - w) * codes + w * codes[j]
    mixed_loops = [(1 - w[:, :, None]) * lp + w[:, :, None] * lp[j] for lp in batch["loops"]]
    x = batch["mix_points"]
    with torch.no_grad():
        seg = torch.stack([loops_to_segments([lp[i] for lp in mixed_loops]) for i in range(len(j))]).to(x)
        alpha = biot_savart(x, seg, method=biot_savart_method)
    cs = evaluate_current(field, x, alpha, field.condition(mixed_codes, mixed_loops), create_graph=True)
    return cs.omega.norm(dim=-1).mean()


class ShapeSpaceObjective(ReconstructionObjective):
    """The shape-space objective: §5.3's (current loss with the anisotropic metric + surface loss) and three
    optional terms, each weighed by `loss_weights`:
    - ``interpolant_mass`` (`interpolant_mass`), present when the batch carries interpolants
      (``data.interpolant_points`` > 0): the Euclidean mass of currents decoded at random convex combinations
      of the batch's codes and loops;
    - ``code_norm`` with `code_penalty`: E_i |z_i|² over the batch's codes (DeepSDF's prior on the codes; the
      paper has none);
    - ``loop_correspondence``, for a field that has one (a template shape space,
      `deepcurrents.models.template_field`): its deformation of the batch's loops onto the template's.

    With none of them (the defaults), the terms are exactly `ReconstructionObjective`'s.
    """

    def __init__(self, metric=None, surface_loss: bool = _S.surface_loss, margin: float = _S.margin,
                 code_penalty: bool = _S.code_penalty):
        super().__init__(metric, surface_loss, margin)
        self.code_penalty = bool(code_penalty)

    def __call__(self, field, batch: dict) -> dict[str, torch.Tensor]:
        terms = super().__call__(field, batch)
        if "mix_points" in batch:
            terms["interpolant_mass"] = interpolant_mass(field, batch, self.biot_savart_method)
        if self.code_penalty and "codes" not in batch:
            terms["code_norm"] = field.codes(batch["shape_index"]).pow(2).sum(-1).mean()
        if hasattr(field, "loop_correspondence") and "codes" not in batch:
            terms["loop_correspondence"] = field.loop_correspondence(batch)
        return terms


class PlanarCurrentObjective(CurrentObjective):
    """L_curr of eq. 21 in the plane: α is the point-pair form of the batch's ``pair`` (B, 2, 2) = (a, b)."""

    def boundary_form(self, batch: dict) -> torch.Tensor:
        pair = batch["pair"]
        return point_pair_form(batch["points"], pair[:, 0], pair[:, 1])
