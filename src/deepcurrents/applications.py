"""The application registry: one record per application, asked by validation, evaluation, the viewer and the scripts.

An application is known by its datamodule. A record names, as import paths (so that asking costs no import of
torch or of the evaluators), the datamodule classes that are this application, its evaluator and how the viewer
shows it, and which application-specific settings it accepts. A new application is one `register(Application(...))`
beside its code (see docs/architecture.md, "Adding a new application").

    minimal surface    MinimalSurfaceData                 evaluate_minimal          no target mesh, no eval:
    reconstruction     ReconstructionData, BodyPartData   evaluate_reconstruction   eval: ReconstructionEval
    shape space        ShapeSpaceData                     evaluate_shape_space      eval: ShapeSpaceEval
    planar             PlanarPairData                     evaluate_planar           2-D: not in the 3-D viewer
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from deepcurrents.config.evaluation import PREFIX as EVAL_PREFIX
from deepcurrents.config.evaluation import ReconstructionEval, ShapeSpaceEval
from deepcurrents.errors import ConfigError

# How the viewer shows a run: one current, a shape space's two shapes and blend, or not at all (planar runs).
VIEWS = ("single", "shape_space", None)


@dataclass(frozen=True)
class Application:
    """One application of the framework.

    name: what it is called in reports ("a checkpoint of a <name> run"); datamodules: the `_target_` import paths
    of its datamodule classes (a subclass registered nowhere counts as its nearest registered base); evaluator: the
    import path of `(datamodule, field, out_dir=None, title="", mesh: MeshSettings) -> metrics`; view: one of
    `VIEWS`; has_target_surface: its data has a target mesh (so `mesh.level=surface` can average f over it);
    reads_prune_relative: its evaluator passes `mesh.prune_relative` on to the meshing (others refuse a non-zero
    one); evaluation: the class of its `eval:` settings (`deepcurrents.config.evaluation`), None if it has none.
    """

    name: str
    datamodules: tuple[str, ...]
    evaluator: str
    view: str | None
    has_target_surface: bool = False
    reads_prune_relative: bool = False
    evaluation: type | None = None

    def __post_init__(self):
        if not self.datamodules:
            raise ValueError(f"application {self.name!r}: give at least one datamodule class")
        if self.view not in VIEWS:
            raise ValueError(f"application {self.name!r}: view must be one of {VIEWS}, not {self.view!r}")

    def load_evaluator(self) -> Callable[..., dict]:
        """The evaluator function (imported now)."""
        return _load(self.evaluator)

    def eval_settings(self, node=None):
        """Its `eval:` settings from a config mapping or an instance (None: the defaults); None for an application
        without any, which refuses a non-empty `eval:` in one line."""
        if self.evaluation is not None and isinstance(node, self.evaluation):
            return node
        if self.evaluation is None:
            if node:
                key = next(iter(node))
                raise ConfigError(f"{EVAL_PREFIX}{key}: a {self.name} run has no eval: settings")
            return None
        return self.evaluation.from_config(node)


def _load(path: str):
    module, _, name = path.rpartition(".")
    return getattr(importlib.import_module(module), name)


APPLICATIONS: list[Application] = [
    Application("minimal surface", ("deepcurrents.data.minimal.MinimalSurfaceData",),
                "deepcurrents.evaluation.minimal.evaluate_minimal", "single"),
    Application("single-surface reconstruction", ("deepcurrents.data.reconstruction.ReconstructionData",
                                                  "deepcurrents.data.reconstruction.BodyPartData"),
                "deepcurrents.evaluation.reconstruction.evaluate_reconstruction", "single",
                has_target_surface=True, reads_prune_relative=True, evaluation=ReconstructionEval),
    Application("shape space", ("deepcurrents.data.shape_space.ShapeSpaceData",),
                "deepcurrents.evaluation.shape_space.evaluate_shape_space", "shape_space", has_target_surface=True,
                evaluation=ShapeSpaceEval),
    Application("planar (Figure 1)", ("deepcurrents.data.planar.PlanarPairData",),
                "deepcurrents.evaluation.planar.evaluate_planar", None),
]


def register(app: Application) -> Application:
    """Add an application (ahead of the built-in ones, so that it may claim a subclass of theirs)."""
    APPLICATIONS.insert(0, app)
    return app


def unregister(app: Application) -> None:
    """Remove a registered application (tests; a plug-in unloading)."""
    APPLICATIONS.remove(app)


def of_target(target: str | None) -> Application | None:
    """The application whose datamodule is the `_target_` import path `target`, or None."""
    return next((app for app in APPLICATIONS if target in app.datamodules), None)


def of_datamodule(datamodule) -> Application:
    """The application of a datamodule instance: its class or its nearest registered base class; else
    `ConfigError` naming the class."""
    for cls in type(datamodule).__mro__:
        app = of_target(f"{cls.__module__}.{cls.__qualname__}")
        if app is not None:
            return app
    raise ConfigError(f"no application is registered for datamodule {type(datamodule).__name__}: register one with "
                      "deepcurrents.applications.register")


def of_config(cfg) -> Application | None:
    """The application of a run config (its `data._target_`), or None for a datamodule registered nowhere."""
    data = cfg.get("data") if cfg is not None else None
    return of_target(str(data.get("_target_"))) if data is not None else None


def eval_settings_of(cfg):
    """The `eval:` settings of a run config (or a saved one): its application's class with the config's values;
    None for an application without settings or a datamodule registered nowhere."""
    app = of_config(cfg)
    return None if app is None else app.eval_settings(cfg.get("eval"))
