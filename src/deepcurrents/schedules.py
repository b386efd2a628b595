"""Learning-rate schedules beyond torch's own, as `LambdaLR` factories usable from `conf/scheduler/`."""

from __future__ import annotations

import logging
import math

import torch

from deepcurrents.errors import ConfigError

log = logging.getLogger(__name__)


def warmup_cosine_factor(step: int, warmup_steps: int, total_steps: int, final_fraction: float) -> float:
    """lr multiplier at `step`: linear from 1/warmup to 1 over `warmup_steps`, then a half cosine from 1 down to
    `final_fraction` at `total_steps` (and `final_fraction` after it)."""
    if step < warmup_steps:
        return (step + 1) / warmup_steps
    span = max(total_steps - warmup_steps, 1)
    t = min((step - warmup_steps) / span, 1.0)
    return final_fraction + (1 - final_fraction) * 0.5 * (1 + math.cos(math.pi * t))


def warmup_cosine(optimizer: torch.optim.Optimizer, total_steps: int, warmup_steps: int = 0,
                  final_fraction: float = 0.01) -> torch.optim.lr_scheduler.LambdaLR:
    """Linear warm-up, then cosine decay to `final_fraction` × lr at `total_steps` (stepped every step)."""
    if not isinstance(total_steps, int) or total_steps < 1:
        raise ConfigError(f"scheduler.total_steps={total_steps!r}: must be a positive integer")
    if not isinstance(warmup_steps, int) or warmup_steps < 0:
        raise ConfigError(f"scheduler.warmup_steps={warmup_steps!r}: must be a non-negative integer")
    if warmup_steps >= total_steps:  # e.g. a preset's warm-up under a short trainer.max_steps override
        short = total_steps // 10
        log.warning("scheduler.warmup_steps=%d is not below total_steps=%d: warming up for %d steps instead",
                    warmup_steps, total_steps, short)
        warmup_steps = short
    if not 0 <= final_fraction <= 1:
        raise ConfigError(f"scheduler.final_fraction={final_fraction}: must be in [0, 1]")
    return torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: warmup_cosine_factor(s, warmup_steps, total_steps, final_fraction))
