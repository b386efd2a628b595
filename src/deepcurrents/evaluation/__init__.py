"""Evaluation per application, called by the training callbacks and by the scripts; datamodules only supply data.

`evaluate_run(datamodule, field, out_dir, title, mesh)` evaluates with the evaluator that the application registry
(`deepcurrents.applications`) names for the datamodule's application:

    minimal surfaces  `minimal.evaluate_minimal`                 mass area, mesh, distance to an exact surface
    reconstruction    `reconstruction.evaluate_reconstruction`   Chamfer / F-score / normals against the target
    shape spaces      `shape_space.evaluate_shape_space`         training fidelity, held-out fits, code usage
    planar (Fig. 1)   `planar.evaluate_planar`                   mass length, where the mass lies

Each takes (datamodule, field, out_dir=None, title="", mesh: MeshSettings) and returns its metrics (numbers), and
writes its files (meshes, pictures, metrics.json) to out_dir. `mesh.prune_relative` (dropping faint pieces of the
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


def evaluate_run(datamodule, field, out_dir=None, title: str = "", mesh: MeshSettings = DEFAULT_MESH) -> dict:
    """Evaluate `field` with the evaluator of `datamodule`'s application (see the module docstring)."""
    app = applications.of_datamodule(datamodule)
    if mesh.prune_relative and not app.reads_prune_relative:
        raise ConfigError(f"mesh.prune_relative={mesh.prune_relative:g}: the relative threshold is read by the "
                          f"reconstruction evaluator only, and this is a {type(datamodule).__name__} run; use 0")
    return app.load_evaluator()(datamodule, field, out_dir, title, mesh)


__all__ = ["DEFAULT_MESH", "MeshSettings", "evaluate_run", "evaluator_for"]
