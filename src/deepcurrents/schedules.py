"""Learning-rate schedules beyond torch's own, as `LambdaLR` factories usable from `conf/scheduler/`."""

from __future__ import annotations

import logging
import math

import torch

from deepcurrents.errors import ConfigError

log = logging.getLogger(__name__)


def warmup_cosine_factor(step: int, warmup_steps: int, total_steps: int, final_fraction: float,
                         time_fraction: float = 0.0) -> float:
    """lr multiplier at `step`: linear from 1/warmup to 1 over `warmup_steps`, then a half cosine from 1 down to
    `final_fraction` at `total_steps` (and `final_fraction` after it).

    `time_fraction` (share of a training-time budget spent, ≥ 0) is a second clock: the cosine's progress is the
    larger of the two, so the decay ends with whichever of max_steps and the budget ends the run first. Under a
    time horizon the warm-up ramp is capped by the cosine (min of the two), which keeps the factor continuous."""
    ramp = (step + 1) / warmup_steps if step < warmup_steps else 1.0
    span = max(total_steps - warmup_steps, 1)
    t = min(max((step - warmup_steps) / span, time_fraction, 0.0), 1.0)
    cosine = final_fraction + (1 - final_fraction) * 0.5 * (1 + math.cos(math.pi * t))
    return min(ramp, cosine) if step < warmup_steps else cosine


class BudgetedLambdaLR(torch.optim.lr_scheduler.LambdaLR):
    """LambdaLR that also knows the share of the training-time budget spent.

    `training_clock` is set at the start of fitting by `deepcurrents.callbacks.TrainingClock` (any object with
    `training_seconds_so_far()`); until then, and without one, the time share is 0."""

    def __init__(self, optimizer, factor, total_seconds: float):
        self.training_clock = None
        self.total_seconds = float(total_seconds)
        super().__init__(optimizer, lambda s: factor(s, self.time_fraction()))

    def state_dict(self) -> dict:
        """LambdaLR's state without the clock (a callback: checkpoints hold tensors and plain values only, and
        the clock saves its own state)."""
        state = super().state_dict()
        state.pop("training_clock", None)
        return state

    def load_state_dict(self, state_dict: dict) -> None:
        clock = self.training_clock
        super().load_state_dict(state_dict)
        self.training_clock = clock

    def time_fraction(self) -> float:
        clock = self.training_clock
        return 0.0 if clock is None else clock.training_seconds_so_far() / self.total_seconds


def warmup_cosine(optimizer: torch.optim.Optimizer, total_steps: int, warmup_steps: int = 0,
                  final_fraction: float = 0.01, total_seconds: float | None = None
                  ) -> torch.optim.lr_scheduler.LambdaLR:
    """Linear warm-up, then cosine decay to `final_fraction` × lr at `total_steps` (stepped every step).

    With `total_seconds` (usually `${budget.train_seconds}`), the decay also ends at that many seconds of training
    (as measured by the TrainingClock, evaluations excluded), whichever comes first; `total_steps` may then be -1
    (the budget alone ends the run)."""
    if total_seconds is not None:
        try:
            total_seconds = float(total_seconds)
        except (TypeError, ValueError):
            raise ConfigError(f"scheduler.total_seconds={total_seconds!r}: must be a positive number of seconds "
                              "or null") from None
        if not total_seconds > 0:
            raise ConfigError(f"scheduler.total_seconds={total_seconds!r}: must be a positive number of seconds or null")
        if isinstance(total_steps, int) and total_steps == -1:
            total_steps = 2**62  # no step horizon: the time alone decides
    if not isinstance(total_steps, int) or total_steps < 1:
        raise ConfigError(f"scheduler.total_steps={total_steps!r}: must be a positive integer"
                          + ("" if total_seconds is not None else " (or -1 with scheduler.total_seconds)"))
    if not isinstance(warmup_steps, int) or warmup_steps < 0:
        raise ConfigError(f"scheduler.warmup_steps={warmup_steps!r}: must be a non-negative integer")
    if warmup_steps >= total_steps:  # e.g. a preset's warm-up under a short trainer.max_steps override
        short = total_steps // 10
        log.warning("scheduler.warmup_steps=%d is not below total_steps=%d: warming up for %d steps instead",
                    warmup_steps, total_steps, short)
        warmup_steps = short
    if not 0 <= final_fraction <= 1:
        raise ConfigError(f"scheduler.final_fraction={final_fraction}: must be in [0, 1]")
    if total_seconds is None:
        return torch.optim.lr_scheduler.LambdaLR(
            optimizer, lambda s: warmup_cosine_factor(s, warmup_steps, total_steps, final_fraction))
    return BudgetedLambdaLR(
        optimizer, lambda s, tf: warmup_cosine_factor(s, warmup_steps, total_steps, final_fraction, tf), total_seconds)
