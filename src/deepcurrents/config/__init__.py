"""Typed settings: the rule vocabulary (`rules`), settings dataclasses (`settings`), the `mesh:` group (`mesh`),
the run's own keys and the groups' rules (`run`), and their place in Hydra's ConfigStore (`store`). Nothing here
imports torch: a config is checked before anything heavy is loaded."""
