"""Point samplers for the current loss, and the step-indexed streams every application trains on."""

from __future__ import annotations

import torch
from torch.utils.data import IterableDataset, get_worker_info

# Distinct seeds give disjoint (seed, step) streams for runs of up to this many steps.
STEP_SEED_STRIDE = 1_000_000_007


def step_generator(seed: int, step: int) -> torch.Generator:
    """The generator of training step `step`: samples depend on (seed, step) only, so a resumed run
    draws exactly the samples the uninterrupted run would have (no sampler state to save or to lose to
    the DataLoader's prefetching)."""
    return torch.Generator().manual_seed(seed * STEP_SEED_STRIDE + step)


class StepStream(IterableDataset):
    """An endless stream with one batch per training step from `self.start`: step k's batch is
    `draw(generator_of(k), k)`, a function of (seed, k) alone. DataLoader workers take every num_workers-th
    step, so the batches arrive in step order whatever the number of workers. Subclasses set `seed` and
    `start` and define `draw`."""

    seed: int
    start: int

    def generator_of(self, step: int) -> torch.Generator:
        return step_generator(self.seed, step)

    def draw(self, generator: torch.Generator, step: int) -> dict:
        raise NotImplementedError

    def __iter__(self):
        info = get_worker_info()
        step, stride = (self.start, 1) if info is None else (self.start + info.id, info.num_workers)
        while True:
            yield self.draw(self.generator_of(step), step)
            step += stride


def uniform_box(n: int, lo: float = -1.0, hi: float = 1.0, generator: torch.Generator | None = None,
                batch: int | None = None) -> torch.Tensor:
    """n points uniform in [lo, hi]³: (n, 3), or (batch, n, 3)."""
    shape = (n, 3) if batch is None else (batch, n, 3)
    return lo + (hi - lo) * torch.rand(shape, generator=generator)
