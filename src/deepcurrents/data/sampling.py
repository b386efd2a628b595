"""Point samplers for the current loss."""

from __future__ import annotations

import torch


def uniform_box(n: int, lo: float = -1.0, hi: float = 1.0, generator: torch.Generator | None = None,
                batch: int | None = None) -> torch.Tensor:
    """n points uniform in [lo, hi]³: (n, 3), or (batch, n, 3)."""
    shape = (n, 3) if batch is None else (batch, n, 3)
    return lo + (hi - lo) * torch.rand(shape, generator=generator)
