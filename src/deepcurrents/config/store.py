"""The typed settings in Hydra's ConfigStore: conf/train.yaml composes `run_settings` (`RunSettings()`: the run's
own keys, `budget:`, `mesh:`) first, so their defaults are written once, in `deepcurrents.config.run`;
conf/data/<option>.yaml composes `data_settings/<option>` (`config.data`) under its `_target_`, and
conf/objective/<option>.yaml `objective_settings/<option>` (`config.objective`); then
`eval/<data option>`, the chosen application's `eval:` defaults (`config.evaluation`); the per-category
experiments (`exp=heads`, `exp=recon_torso`, ...) are the rows of `config.experiments`."""

from __future__ import annotations

from hydra.core.config_store import ConfigStore

from deepcurrents.config.data import DATA_SETTINGS
from deepcurrents.config.evaluation import EVAL_OF_DATA
from deepcurrents.config.experiments import CATEGORY_EXPERIMENTS, experiment_node
from deepcurrents.config.objective import OBJECTIVE_SETTINGS
from deepcurrents.config.run import run_defaults
from deepcurrents.config.settings import defaults

RUN_SETTINGS = "run_settings"


def register() -> None:
    """Store `run_settings`, the data settings, the `eval` options and the per-category experiments (idempotent; `import deepcurrents` calls it)."""
    cs = ConfigStore.instance()
    cs.store(name=RUN_SETTINGS, node=run_defaults())
    for option, settings in DATA_SETTINGS.items():
        cs.store(group="data_settings", name=option, node=defaults(settings))
    for option, settings in OBJECTIVE_SETTINGS.items():
        cs.store(group="objective_settings", name=option, node=defaults(settings))
    for option, settings in EVAL_OF_DATA.items():
        cs.store(group="eval", name=option, node=defaults(settings))
    for name, row in CATEGORY_EXPERIMENTS.items():
        cs.store(group="exp", name=name, node=experiment_node(*row), package="_global_")
