"""Evaluation per application, called by the training callbacks and by the scripts; datamodules only supply data.

`evaluate_run(datamodule, field, out_dir, title, mesh, evaluation)` evaluates with the evaluator that the application
registry (`deepcurrents.applications`) names for the datamodule's application:

    minimal surfaces  `minimal.evaluate_minimal`                 mass area, mesh, distance to an exact surface
    reconstruction    `reconstruction.evaluate_reconstruction`   Chamfer / F-score / normals against the target
    shape spaces      `shape_space.evaluate_shape_space`         training fidelity, held-out fits, code usage
    planar (Fig. 1)   `planar.evaluate_planar`                   mass length, where the mass lies

Each takes (datamodule, field, out_dir=None, title="", mesh: MeshSettings, evaluation) and returns its metrics
(numbers), and writes its files (meshes, pictures, metrics.json) to out_dir; `evaluation` is the run's `eval:`
settings as the application's class (`deepcurrents.config.evaluation`), None for an application without any. `mesh.prune_relative` (dropping faint pieces of the
level set) is read only by the applications registered with `reads_prune_relative`; `evaluate_run` refuses a
non-zero value for any other, for every caller (training callbacks, `src/evaluate.py`), in one line.
"""

from __future__ import annotations

from collections.abc import Callable

from deepcurrents import applications
from deepcurrents.config.mesh import DEFAULT_MESH, MeshSettings
from deepcurrents.errors import ConfigError

Evaluator = Callable[..., dict]


def evaluator_for(datamodule) -> Evaluator:
    """The evaluator of the datamodule's application (a clear error for a datamodule without one)."""
    return applications.of_datamodule(datamodule).load_evaluator()


def checked_settings(datamodule, mesh: MeshSettings = DEFAULT_MESH, evaluation=None):
    """The `eval:` settings of a run of this data (`evaluation`: a mapping such as the run's `eval:`, an instance,
    or None for the defaults), checked against the data; the one-line `ConfigError` of a setting that does not
    fit it. Also refuses a non-zero `mesh.prune_relative` where the evaluator does not read it. Training calls
    this before anything is written."""
    return _checked(applications.of_datamodule(datamodule), datamodule, mesh, evaluation)


def _checked(app: applications.Application, datamodule, mesh: MeshSettings, evaluation):
    if mesh.prune_relative and not app.reads_prune_relative:
        raise ConfigError(f"mesh.prune_relative={mesh.prune_relative:g}: the relative threshold is read by the "
                          f"reconstruction evaluator only, and this is a {type(datamodule).__name__} run; use 0")
    settings = app.eval_settings(evaluation)
    return None if settings is None else settings.checked(datamodule)


def evaluate_run(datamodule, field, out_dir=None, title: str = "", mesh: MeshSettings = DEFAULT_MESH,
                 evaluation=None) -> dict:
    """Evaluate `field` with the evaluator of `datamodule`'s application (see the module docstring)."""
    app = applications.of_datamodule(datamodule)
    settings = _checked(app, datamodule, mesh, evaluation)
    return app.load_evaluator()(datamodule, field, out_dir, title, mesh, settings)


__all__ = ["DEFAULT_MESH", "MeshSettings", "checked_settings", "evaluate_run", "evaluator_for"]
