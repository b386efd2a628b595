"""Guards that keep long runs safe: atomic checkpoint files, non-finite steps, finite checkpoints."""

from __future__ import annotations

import math
import os
from pathlib import Path

import torch
from lightning_fabric.plugins.io.torch_io import TorchCheckpointIO

from deepcurrents.errors import DeepCurrentsError


class NonFiniteTrainingError(DeepCurrentsError):
    """Training produced non-finite losses or gradients too many times in a row."""


class AtomicCheckpointIO(TorchCheckpointIO):
    """Write each checkpoint to `<path>.tmp`, fsync, then rename over `<path>`.

    A crash (or SIGKILL) while saving leaves the previous checkpoint intact: rename is atomic on POSIX.
    """

    def save_checkpoint(self, checkpoint, path, storage_options=None):
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as fh:
            torch.save(checkpoint, fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)

    def load_checkpoint(self, path, map_location=None, weights_only=None):
        # weights_only: a checkpoint from elsewhere cannot run code when it is loaded.
        return torch.load(path, map_location=map_location or "cpu", weights_only=True)


def all_finite(tensors) -> bool:
    return all(bool(torch.isfinite(t).all()) for t in tensors if t is not None and t.is_floating_point())


def nonfinite_entries(state_dict: dict) -> list[str]:
    """Names of floating tensors in a state dict that hold NaN or inf."""
    return [k for k, v in state_dict.items()
            if torch.is_tensor(v) and v.is_floating_point() and not bool(torch.isfinite(v).all())]


class NonFiniteGuard:
    """Counts skipped steps; raises after `max_consecutive` non-finite steps in a row.

    Args:
        max_consecutive: stop the run after this many consecutive bad steps (one bad batch is skipped,
            a diverged run is stopped instead of spinning).
    """

    def __init__(self, max_consecutive: int = 20):
        self.max_consecutive = max_consecutive
        self.skipped = 0
        self.consecutive = 0

    def good(self) -> None:
        self.consecutive = 0

    def bad(self, what: str, step: int, last_checkpoint: str | None) -> None:
        self.skipped += 1
        self.consecutive += 1
        if self.consecutive >= self.max_consecutive:
            where = last_checkpoint or "none written yet"
            raise NonFiniteTrainingError(
                f"{self.consecutive} consecutive training steps had a non-finite {what} (last at step {step}); "
                f"stopping. Last good checkpoint: {where}. Lower the learning rate or check the data, then "
                f"resume with ckpt_path=<checkpoint>.")


def is_finite_scalar(x: torch.Tensor) -> bool:
    return math.isfinite(float(x.detach()))
