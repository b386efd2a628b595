"""Data for minimal surfaces (§5.1): a fixed boundary Γ and fresh uniform samples of U every step."""

from __future__ import annotations

import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader

from deepcurrents.config.data import MinimalData
from deepcurrents.data.importance import NearSurfaceSampler
from deepcurrents.data.sampling import STEP_SEED_STRIDE, StepStream, step_generator, uniform_box  # noqa: F401 (step_generator re-exported)
from deepcurrents.geometry.curves import Boundary, check_inside_domain

# The defaults of a minimal surface's data (config.data: each written there once).
_D = MinimalData()


class UniformBoxStream(StepStream):
    """An endless stream of batches {points (1, N, 3), segments (1, S, 2, 3)}, one per step from `start`.

    With a `near` sampler (`NearSurfaceSampler.near_curve`) a share of the points lies near Γ and the batch also
    carries their importance weights, metric_weights (1, N), which keep the loss the paper's E_U|ω|.
    """

    def __init__(self, segments: torch.Tensor, points_per_step: int, domain=(-1.0, 1.0), seed: int = 0,
                 start: int = 0, near=None):
        self.segments, self.n, self.domain = segments, points_per_step, tuple(domain)
        self.seed, self.start, self.near = seed, start, near

    def draw(self, generator: torch.Generator, step: int) -> dict:
        if self.near is None:
            return {"points": uniform_box(self.n, *self.domain, generator=generator, batch=1),
                    "segments": self.segments[None]}
        x, w = self.near.sample(self.n, generator)
        return {"points": x[None], "segments": self.segments[None], "metric_weights": w.float()[None]}


class MinimalSurfaceData(pl.LightningDataModule):
    """Boundary + uniform sampler.

    Args:
        boundary: config of `Boundary.from_config` (name, and its parameters or a file path).
        points_per_step: samples of U per step (paper: 4096).
        domain: U = [lo, hi]³ (paper: [-1, 1]³).
        seed: seed of the sample stream.
        near_boundary_fraction, near_boundary_radius: importance sampling (not the paper's): this share of the
            points is drawn from the voxels within the radius of Γ, with weights that keep the loss an unbiased
            estimate of E_U|ω| (`deepcurrents.data.importance`); 0 (the default) is the paper's uniform sampling.
    """

    def __init__(self, boundary: dict, points_per_step: int = _D.points_per_step, domain=_D.domain, seed: int = 0,
                 near_boundary_fraction: float = _D.near_boundary_fraction,
                 near_boundary_radius: float = _D.near_boundary_radius):
        super().__init__()
        self.boundary_cfg = dict(boundary)
        self.boundary = Boundary.from_config(**self.boundary_cfg)
        self.points_per_step, self.domain, self.seed = points_per_step, tuple(domain), seed
        check_inside_domain(self.boundary, self.domain)
        self.near = None
        if near_boundary_fraction != 0:  # a negative share is refused by the sampler
            self.near = NearSurfaceSampler.near_curve(self.boundary.segments(), self.domain, near_boundary_fraction,
                                                      near_boundary_radius)

    @property
    def domain_volume(self) -> float:
        lo, hi = self.domain
        return (hi - lo) ** 3

    def train_dataloader(self) -> DataLoader:
        start = self.trainer.global_step if self.trainer is not None else 0  # restored before this call
        stream = UniformBoxStream(self.boundary.segments(), self.points_per_step, self.domain, self.seed, start,
                                  self.near)
        return DataLoader(stream, batch_size=None, num_workers=0)
