"""DeepCurrents: neural currents for learning surfaces with boundary.

Importing the package puts its typed settings and per-category experiments into Hydra's ConfigStore (conf/train.yaml
composes them) and registers the configs' resolvers (`${loops_of:...}`, `${run_group:...}`)."""

import deepcurrents.resolvers  # noqa: F401  (registers the resolvers on import)
from deepcurrents.config.store import register as _register_settings

_register_settings()
