"""Training-step shapes of the three applications, each built for several implementations.

Scenarios (points per step, conditioning):
    minimal  §5.1: 4096 uniform points, trefoil (100 segments), Euclidean metric.
    recon    §5.2: 4000 uniform points with a projected metric B_x = I − n nᵀ (synthetic normals) and
             4000 surface points for the hinge surface loss (2 × 4000 extra evaluations of f).
    shape    §5.3: batch 8 × (4000 points + 4000 surface points), decoder input
             [z (256) | z_Γ1 (128) | z_Γ2 (128) | RFF (2048)] = 2048 + 512, trainable codes (a stand-in for
             latent codes and boundary encoders).

Implementations:
    literal      the paper written out (`benchmark/literal.py`): autograd with create_graph.
    framework    CurrentModule + CurrentObjective with model.grad=autograd and eq. 15 as written (the
                 straightforward path).
    fast_fp32    the same module with model.grad=explicit, fp32, and the fused Biot–Savart form.
    fast_bf16    explicit, bf16 matrix products.
    fast_bf16_compiled  explicit, bf16, torch.compile'd elementwise kernels.
"""

from __future__ import annotations

import functools

import torch
from torch import nn

from deepcurrents.benchmark import literal
from deepcurrents.current import project_out
from deepcurrents.geometry.curves import Boundary
from deepcurrents.models.field import NeuralField, build_field
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.objectives import CurrentObjective, condition_of, surface_hinge
from deepcurrents.systems.current_module import CurrentModule

SCENARIOS = {
    "minimal": {"batch": 1, "points": 4096, "surface_points": 0, "cond_dim": 0, "metric": False},
    "recon": {"batch": 1, "points": 4000, "surface_points": 4000, "cond_dim": 0, "metric": True,
              "surface_active": 0.08},
    "shape": {"batch": 8, "points": 4000, "surface_points": 4000, "cond_dim": 512, "metric": False,
              "surface_active": 0.4},
}
# "surface_active": the share of surface points whose hinge (eq. 24) is active mid-training, as measured in
# recon_hand and the hands_cpu shape space. The benchmark's margin is set at that quantile of the initial
# network's drop f(x − εn) − f(x + εn), so that the fast rows (which differentiate active points only) do the
# work they do mid-training; the literal and framework rows differentiate every point whatever the share.
IMPLEMENTATIONS = ("literal", "framework", "fast_fp32", "fast_bf16", "fast_bf16_compiled")
PAPER_LR = 5e-4
# Surface loss (eq. 24): margin δ and offset ε.
SURFACE_MARGIN, SURFACE_EPS = 0.01, 0.02


def step_flops(points: int, surface_points: int, cond_dim: int, m: int = 1024, width: int = 256,
               hidden: int = 4) -> float:
    """FLOPs of one step by the paper's convention: 2 per multiply-add, ×3 for a backward, ×2 for ∇f.

    12 · points · weights (the decoder on its full input, plus the 3×m RFF projection); surface-loss points
    cost 6 · weights each (forward + backward, no ∇f). For §5.1 this is 35.6 GFLOP, the figure the paper's
    FLOP count gives. The same count is used for every implementation (the explicit path skips the
    condition's per-point product, so it does slightly less work than counted for `shape`).
    """
    weights = 3 * m + (2 * m + cond_dim + 1) * width + (hidden - 1) * (width + 1) * width + width + 1
    return 12.0 * points * weights + 6.0 * 2 * surface_points * weights


class ProjectedMetric:
    """B_x = I − n nᵀ with normals from the batch (synthetic stand-in for §5.2's closest-face normals)."""

    def __call__(self, omega, batch=None):
        n = batch["normals"]
        return project_out(omega, n).norm(dim=-1)


class SurfaceObjective:
    """Current loss (optionally with the projected metric) plus the surface hinge loss (eq. 24).

    dense: the straightforward form (every surface point differentiated; with autograd mode's concatenated
    conditioned forward in the framework row); otherwise active points only (`objectives.surface_hinge`).
    """

    def __init__(self, biot_savart_method: str, metric: bool, dense: bool, margin: float = SURFACE_MARGIN):
        self.current = CurrentObjective(ProjectedMetric() if metric else None, biot_savart_method)
        self.dense, self.margin = dense, margin

    def __call__(self, field, batch):
        terms = self.current(field, batch)
        s, n = batch["surface"], batch["surface_normals"]
        eps = torch.full(s.shape[:-1], SURFACE_EPS, dtype=s.dtype, device=s.device)
        hinge = surface_hinge(field, s, n, eps, self.margin, condition_of(field, batch), screen=not self.dense)
        terms["surface"] = hinge.mean()
        return terms


def margin_for_active_share(f, batch: dict, share: float) -> float:
    """The hinge margin at which `share` of the batch's surface points are active for field f(x, cond)."""
    s, n = batch["surface"], batch["surface_normals"]
    with torch.no_grad():
        drop = f(s - SURFACE_EPS * n) - f(s + SURFACE_EPS * n)
    return float(torch.quantile(drop.flatten().double(), share))


class CodedField(NeuralField):
    """A conditioned field owning per-shape codes (stand-in for latent codes + boundary encoders, §5.3)."""

    def __init__(self, *args, num_shapes: int = 8, **kw):
        super().__init__(*args, **kw)
        self.codes = nn.Parameter(0.1 * torch.randn(num_shapes, self.condition_dim))

    def encode_condition(self, batch):
        return self.codes[batch["index"]]


def make_batch(scenario: str, segments: torch.Tensor, generator: torch.Generator, device) -> dict:
    """Fresh samples for one step of a scenario (drawn on CPU, moved to device)."""
    sc = SCENARIOS[scenario]
    b, n = sc["batch"], sc["points"]
    pts = torch.rand(b, n, 3, generator=generator) * 2 - 1
    batch = {"points": pts, "segments": segments[None].expand(b, *segments.shape).contiguous(),
             "index": torch.arange(b) % 8}
    if sc["metric"]:
        nrm = torch.randn(b, n, 3, generator=generator)
        batch["normals"] = nrm / nrm.norm(dim=-1, keepdim=True)
    if sc["surface_points"]:
        k = sc["surface_points"]
        s = torch.rand(b, k, 3, generator=generator) - 0.5
        sn = torch.randn(b, k, 3, generator=generator)
        batch["surface"], batch["surface_normals"] = s, sn / sn.norm(dim=-1, keepdim=True)
    return {k: v.to(device) for k, v in batch.items()}


class Step:
    """One implementation of one scenario: `run()` performs a full training step (sampling included)."""

    def __init__(self, scenario: str, impl: str, device="cpu", seed: int = 0):
        self.scenario, self.impl, self.device = scenario, impl, torch.device(device)
        sc = SCENARIOS[scenario]
        torch.manual_seed(seed)
        self.segments = Boundary.from_config(name="trefoil").segments().to(self.device)
        self.generator = torch.Generator().manual_seed(seed)
        self.points = sc["batch"] * sc["points"]
        self.flops = step_flops(self.points, sc["batch"] * sc["surface_points"], sc["cond_dim"])
        self.margin = SURFACE_MARGIN
        if sc["surface_points"]:  # a batch apart from the timed ones, to set the margin (see SCENARIOS)
            probe = make_batch(scenario, self.segments.cpu(), torch.Generator().manual_seed(seed + 1), self.device)
        if impl == "literal":
            self.lit = literal.LiteralDeepCurrents(sc["cond_dim"], PAPER_LR, self.device)
            if sc["surface_points"]:
                code = self.lit.codes[probe["index"]] if self.lit.codes is not None else None
                self.margin = margin_for_active_share(lambda x: self.lit.f(x, code), probe, sc["surface_active"])
            return
        grad = "autograd" if impl == "framework" else "explicit"
        precision = "fp32" if impl in ("framework", "fast_fp32") else "bf16"
        kw = {"grad": grad, "precision": precision, "compile": impl.endswith("compiled")}
        enc = RandomFourierFeatures(3, 1024, 2.0, seed=seed)
        if sc["cond_dim"]:
            from deepcurrents.models.mlp import MLP

            dec = MLP(enc.out_dim + sc["cond_dim"], 256, 4, 1, "softplus")
            field = CodedField(enc, dec, sc["cond_dim"], **kw)
        else:
            field = build_field(enc, 256, 4, "softplus", 0, **kw)
        # The straightforward path evaluates eq. 15 as written; the fast rows use the fused form.
        method = "reference" if impl == "framework" else "fused"
        field = field.to(self.device)
        if sc["surface_points"]:
            cond = condition_of(field, probe)
            self.margin = margin_for_active_share(lambda x: field(x, cond), probe, sc["surface_active"])
            objective = SurfaceObjective(method, sc["metric"], dense=impl == "framework", margin=self.margin)
        else:
            objective = CurrentObjective(biot_savart_method=method)
        self.module = CurrentModule(field, objective, functools.partial(torch.optim.Adam, lr=PAPER_LR)).to(self.device)
        self.opt = self.module.configure_optimizers()

    def run(self) -> float:
        batch = make_batch(self.scenario, self.segments.cpu(), self.generator, self.device)
        if self.impl == "literal":
            seg = batch["segments"]
            kw = {}
            if "normals" in batch:
                kw["normals"] = batch["normals"]
            if "surface" in batch:
                kw.update(surf=batch["surface"], surf_n=batch["surface_normals"], margin=self.margin)
            if self.lit.codes is not None:
                kw["idx"] = batch["index"]
            return float(self.lit.train_step(batch["points"], seg[..., 0, :], seg[..., 1, :], **kw))
        loss, _ = self.module.total_loss(batch)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        return float(loss.detach())


def check_same_current(device="cpu") -> dict:
    """The literal and framework Biot–Savart agree (sanity check printed with the benchmark)."""
    seg = Boundary.from_config(name="trefoil").segments().to(device)
    x = torch.rand(1000, 3, device=device) * 2 - 1
    from deepcurrents.geometry.biot_savart import biot_savart

    a = biot_savart(x, seg)
    b = literal.biot_savart(x, seg[:, 0], seg[:, 1])
    return {"biot_savart_max_rel_diff": float((a - b).norm() / a.norm())}


