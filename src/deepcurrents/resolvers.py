"""OmegaConf resolvers the configs use; registered when an entry script imports this module."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf


def run_group(task_name: str) -> str:
    """The wandb group of a run: its task name, and in a multirun also the sweep's folder name, so that the
    jobs of one sweep are grouped together and apart from earlier sweeps of the same task."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        hc = HydraConfig.get()
        if hc.mode == RunMode.MULTIRUN:
            return f"{task_name}/{Path(hc.runtime.output_dir).parent.name}"
    except ValueError:  # not under Hydra (tests composing configs directly)
        pass
    return task_name


def register() -> None:
    if not OmegaConf.has_resolver("run_group"):
        OmegaConf.register_new_resolver("run_group", run_group)


register()
