"""DeepCurrents: neural currents for learning surfaces with boundary.

Importing the package puts its typed settings into Hydra's ConfigStore (conf/train.yaml composes them first)."""

from deepcurrents.config.store import register as _register_settings

_register_settings()
