"""Data of the planar case (Figure 1): a point pair a, b, fresh uniform samples of the square U every step, and
the two candidate curves from a to b (the segment and the semicircle over it).

The current ω = ∇f + α (α: `deepcurrents.geometry.point_pair`) has boundary δ_b − δ_a; E|B_x ω| over U is
minimised by ω concentrating on the B-shortest curve from a to b:
- Euclidean metric (B = I): the straight segment, mass ∫|ω| = scale · |b − a|;
- the data-dependent metric of a target semicircle (`deepcurrents.riemannian_metric.SemicircleMetric`): the
  semicircle, which then costs nothing.
Everything trains through the shared `CurrentModule` (`conf/exp/planar_*.yaml`); `deepcurrents.evaluation.planar`
draws the panel of Figure 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader

from deepcurrents.config.data import PlanarData
from deepcurrents.data.sampling import StepStream
from deepcurrents.errors import ConfigError

# Points of each target curve used to measure distances to it.
TARGET_CURVE_POINTS = 2001


# The defaults of the planar pair's data (config.data: each written there once).
_D = PlanarData()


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

    def __init__(self, start=_D.start, end=_D.end, points_per_step: int = _D.points_per_step, domain=_D.domain,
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
