"""The typed settings in Hydra's ConfigStore: conf/train.yaml composes `run_settings` (`RunSettings()`: the run's
own keys, `budget:`, `mesh:`) first, so their defaults are written once, in `deepcurrents.config.run`."""

from __future__ import annotations

from hydra.core.config_store import ConfigStore

from deepcurrents.config.run import run_defaults

RUN_SETTINGS = "run_settings"


def register() -> None:
    """Store `run_settings` (idempotent; `import deepcurrents` calls it)."""
    ConfigStore.instance().store(name=RUN_SETTINGS, node=run_defaults())
