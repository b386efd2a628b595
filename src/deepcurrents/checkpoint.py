"""Load what a run saved: its config and its field, from a checkpoint alone (safe: weights_only=True)."""

from __future__ import annotations

from pathlib import Path

import hydra
import torch
from omegaconf import OmegaConf

from deepcurrents.errors import DeepCurrentsError


class CheckpointError(DeepCurrentsError):
    """A checkpoint that cannot be used (missing, unreadable, or without the run config)."""


def load_checkpoint(path: str | Path) -> dict:
    """torch.load with weights_only=True: a checkpoint from elsewhere cannot run code when loaded."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - every unreadable file becomes one clear error
        raise CheckpointError(f"{path}: not a loadable checkpoint ({type(e).__name__}: {e})") from None
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or not ckpt.get("config"):
        raise CheckpointError(f"{path}: not a deepcurrents checkpoint (no state_dict or no saved config)")
    return ckpt


def load_field(path: str | Path, device: str = "cpu"):
    """(field, config) from a checkpoint: the network is rebuilt from the saved config, then loaded."""
    ckpt = load_checkpoint(path)
    cfg = OmegaConf.create(ckpt["config"])
    field = hydra.utils.instantiate(cfg.model)
    state = {k[len("field."):]: v for k, v in ckpt["state_dict"].items() if k.startswith("field.")}
    field.load_state_dict(state)
    return field.to(device).eval(), cfg
