"""The planar case of the paper's Figure 1: a current between two points, minimised under two metrics.

In the plane, a curve C from a to b is a 1-current. As a vector field it is ω = scale · ν δ_C (ν the unit
normal of C), and its boundary condition reads curl ω = scale (δ_b − δ_a). The 2-D counterpart of the
Biot–Savart form of eq. 15 is the field of two point vortices of opposite sign:

    α(x) = scale/(2π) · [ J(x − b)/|x − b|² − J(x − a)/|x − a|² ],   J(u, v) = (−v, u),

so α = ∇φ off a cut from a to b, with φ = scale·(θ_b − θ_a)/2π jumping by `scale` across the cut. The
current ω = ∇f + α with a smooth f has the same boundary, and E|B_x ω| over U is minimised by ω
concentrating on the B-shortest curve from a to b:
- Euclidean metric (B = I): the straight segment, mass ∫|ω| = scale · |b − a|;
- the data-dependent metric of a target semicircle (eq. 22 in 2-D, B_x = I − n nᵀ with n the semicircle's
  normal at its closest point, Euclidean where that closest point is an end point): the semicircle, which
  then costs nothing.

Everything trains through the shared `CurrentModule` (`conf/exp/planar_*.yaml`); the datamodule's `evaluate`
writes the panel of Figure 1 (f as a density, α as arrows, |ω|) and the grids it was drawn from.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader

from deepcurrents.current import evaluate_current, project_out
from deepcurrents.data.sampling import StepStream
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE
from deepcurrents.objectives import CurrentObjective
from deepcurrents.utils.atomic import atomic_path, write_metrics_json
from deepcurrents.utils.modes import eval_mode

# |x − p|² is clamped to this many squared units: α stays finite at the end points (it is ~scale/(2π r)
# there, so at r = 1e-4 it is already ~2 and no sample of U lands closer with any real probability).
POINT_VORTEX_MIN_R2 = 1e-8
# Grid of the evaluation picture and of the mass-weighted distances (per axis over U).
PLANAR_GRID = 256
# Points of each target curve used to measure distances to it.
TARGET_CURVE_POINTS = 2001
# Width of the band around a candidate curve inside which mass counts as "on" it (a few grid cells, well
# under the 0.4 separation of the segment and the semicircle's top).
NEAR_BAND = 0.05


def _rot90(u: torch.Tensor) -> torch.Tensor:
    """J(u, v) = (−v, u). (..., 2) → (..., 2)."""
    return torch.stack([-u[..., 1], u[..., 0]], dim=-1)


def point_pair_form(x: torch.Tensor, start: torch.Tensor, end: torch.Tensor,
                    scale: float = BIOT_SAVART_SCALE) -> torch.Tensor:
    """α of the signed point pair δ_end − δ_start (the module docstring's formula).

    Args: x (..., N, 2); start, end (2,) or (..., 2) broadcastable to x's leading dims.
    Returns: α (..., N, 2), finite everywhere.
    """
    def vortex(p):
        r = x - p[..., None, :].to(x)
        return _rot90(r) / (r * r).sum(-1, keepdim=True).clamp_min(POINT_VORTEX_MIN_R2)

    return (scale / (2 * math.pi)) * (vortex(end) - vortex(start))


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


class PlanarCurrentObjective(CurrentObjective):
    """L_curr of eq. 21 in the plane: α is the point-pair form of the batch's ``pair`` (B, 2, 2) = (a, b)."""

    def boundary_form(self, batch: dict) -> torch.Tensor:
        pair = batch["pair"]
        return point_pair_form(batch["points"], pair[:, 0], pair[:, 1])


class UniformSquareStream(StepStream):
    """Endless batches {points (1, N, 2) uniform in U = [lo, hi]², pair (1, 2, 2)}, one per step from `start`."""

    def __init__(self, pair: torch.Tensor, n: int, domain, seed: int, start: int = 0):
        self.pair, self.n, self.domain, self.seed, self.start = pair, n, tuple(domain), seed, start

    def draw(self, generator: torch.Generator, step: int) -> dict:
        lo, hi = self.domain
        return {"points": lo + (hi - lo) * torch.rand((1, self.n, 2), generator=generator), "pair": self.pair[None]}


def semicircle_points(start, end, n: int = TARGET_CURVE_POINTS) -> np.ndarray:
    """The upper semicircle over the diameter [start, end] (start and end on the x-axis direction). (n, 2)."""
    a, b = np.asarray(start, float), np.asarray(end, float)
    c, r = (a + b) / 2, np.linalg.norm(b - a) / 2
    t0 = math.atan2(*(a - c)[::-1])
    t = np.linspace(t0, t0 - math.pi, n)  # from a over the top to b (for a left of b)
    return c + r * np.stack([np.cos(t), np.sin(t)], 1)


def segment_points(start, end, n: int = TARGET_CURVE_POINTS) -> np.ndarray:
    """The straight segment from start to end. (n, 2)."""
    t = np.linspace(0, 1, n)[:, None]
    return (1 - t) * np.asarray(start, float) + t * np.asarray(end, float)


class PlanarPairData(pl.LightningDataModule):
    """A point pair and uniform samples of the square U (Figure 1).

    Args:
        start, end: a and b, the boundary δ_b − δ_a.
        points_per_step: samples of U per step.
        domain: U = [lo, hi]².
        seed: seed of the sample stream.
    """

    def __init__(self, start=(-0.4, 0.0), end=(0.4, 0.0), points_per_step: int = 4096, domain=(-1.0, 1.0),
                 seed: int = 0):
        super().__init__()
        self.start, self.end = torch.tensor(start, dtype=torch.float32), torch.tensor(end, dtype=torch.float32)
        if self.start.shape != (2,) or self.end.shape != (2,):
            raise ConfigError(f"start and end must be 2-D points, got {list(start)} and {list(end)}")
        if torch.equal(self.start, self.end):
            raise ConfigError("start and end coincide: the current would have no boundary")
        lo, hi = float(domain[0]), float(domain[1])
        for name, p in (("data.start", self.start), ("data.end", self.end)):
            if not bool(torch.isfinite(p).all()) or float(p.min()) <= lo or float(p.max()) >= hi:
                raise ConfigError(f"{name}={p.tolist()}: must lie inside data.domain=[{lo:g}, {hi:g}]² (U, where "
                                  "the mass is sampled)")
        self.points_per_step, self.domain, self.seed = points_per_step, tuple(domain), seed

    def train_dataloader(self) -> DataLoader:
        begin = self.trainer.global_step if self.trainer is not None else 0
        pair = torch.stack([self.start, self.end])
        return DataLoader(UniformSquareStream(pair, self.points_per_step, self.domain, self.seed, begin),
                          batch_size=None, num_workers=0)

    def grid(self, n: int = PLANAR_GRID) -> tuple[np.ndarray, torch.Tensor]:
        """Cell-centred grid of U: coordinates (n,) and points (n·n, 2) (row-major, y outer)."""
        lo, hi = self.domain
        c = lo + (hi - lo) * (np.arange(n) + 0.5) / n
        yy, xx = np.meshgrid(c, c, indexing="ij")
        return c, torch.tensor(np.stack([xx.ravel(), yy.ravel()], 1), dtype=torch.float32)

    def sample_current(self, field, n: int = PLANAR_GRID) -> dict[str, np.ndarray]:
        """f, α and ω on the grid: {coords (n,), f (n, n), alpha (n, n, 2), omega (n, n, 2)}."""
        coords, pts = self.grid(n)
        alpha = point_pair_form(pts, self.start, self.end)
        cs = evaluate_current(field, pts, alpha, None, create_graph=False)
        return {"coords": coords, "f": cs.f.reshape(n, n).numpy(), "alpha": alpha.reshape(n, n, 2).numpy(),
                "omega": cs.omega.reshape(n, n, 2).numpy()}

    def evaluate(self, field, out_dir, title: str = "", **_mesh_kw) -> dict:
        """Mass-derived length (Euclidean), and for the segment and the semicircle over [a, b] the mass-weighted
        mean distance of |ω| to each and the fraction of the mass within `NEAR_BAND` of each; writes
        field.npz, planar.png and metrics.json to out_dir."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        with eval_mode(field):
            s = self.sample_current(field)
        density = np.linalg.norm(s["omega"], axis=-1)
        lo, hi = self.domain
        cell = ((hi - lo) / density.shape[0]) ** 2
        _, pts = self.grid(density.shape[0])
        pts = pts.numpy()
        weights = density.ravel() / max(float(density.sum()), 1e-30)
        metrics = {"mass_length": float(density.sum() * cell / BIOT_SAVART_SCALE),
                   "exact_segment_length": float(torch.dist(self.start, self.end))}
        for name, curve in (("segment", segment_points(self.start, self.end)),
                            ("semicircle", semicircle_points(self.start, self.end))):
            d = _distance_to_polyline(pts, curve)
            metrics[f"mean_distance_to_{name}"] = float((weights * d).sum())
            metrics[f"mass_fraction_near_{name}"] = float(weights[d <= NEAR_BAND].sum())
        with atomic_path(out / "field.npz") as tmp:
            np.savez_compressed(tmp, **s, start=self.start.numpy(), end=self.end.numpy())
        from deepcurrents.figures.planar import draw_planar_panel

        draw_planar_panel(s, self.start.numpy(), self.end.numpy(), out / "planar.png", title=title)
        write_metrics_json(out / "metrics.json", metrics)
        return metrics


def _distance_to_polyline(points: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 2) to a densely sampled curve (M, 2), by nearest sample (KD-tree)."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(curve).query(points)
    return d
