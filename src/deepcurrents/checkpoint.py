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


def load_shape_space(path: str | Path, category: str | None = None):
    """(ShapeSpaceField, config) of a shape-space checkpoint; a clear error for a checkpoint of another
    application, or when `category` (the category the caller's shapes come from) is not the checkpoint's:
    one shape space covers one category, so shapes of two categories cannot be interpolated or fitted in it."""
    from deepcurrents.errors import ConfigError
    from deepcurrents.models.shape_space import ShapeSpaceField

    field, cfg = load_field(path)
    if not isinstance(field, ShapeSpaceField):
        raise ConfigError(f"{path}: not a shape-space checkpoint (its model is {cfg.model.get('_target_')}); "
                          "train one with python src/train.py +exp=hands_cpu")
    if category is not None and category != cfg.data.category:
        raise ConfigError(f"category={category}: {path} is a shape space of {cfg.data.category}; shapes of another "
                          f"category cannot be interpolated or fitted in it (train a shape space on {category}, "
                          f"e.g. python src/train.py +exp={category}_cpu)")
    return field, cfg
