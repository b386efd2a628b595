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


# What `loops_of` answers when the category has no readable manifest: the data module then refuses the category
# in its own one-line error (which lists the prepared categories), rather than the resolver failing first.
UNKNOWN_LOOPS = 1


def loops_of(root: str, category: str) -> int:
    """The boundary loops per mesh of a prepared category (its manifest's n_loops), so that a sweep over
    categories with different loop counts (the parts of a body) needs no per-category num_loops."""
    import json

    try:
        return int(json.loads((Path(str(root)) / str(category) / "manifest.json").read_text())["n_loops"])
    except (OSError, ValueError, KeyError, TypeError):
        return UNKNOWN_LOOPS


def register() -> None:
    if not OmegaConf.has_resolver("run_group"):
        OmegaConf.register_new_resolver("run_group", run_group)
    if not OmegaConf.has_resolver("loops_of"):
        OmegaConf.register_new_resolver("loops_of", loops_of)


register()
