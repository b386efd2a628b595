"""Evaluation per application, called by the training callbacks and by the scripts; datamodules only supply data.

`evaluate_run(datamodule, field, out_dir, title, mesh)` picks the evaluator of the datamodule's application:

    minimal surfaces  `minimal.evaluate_minimal`                 mass area, mesh, distance to an exact surface
    reconstruction    `reconstruction.evaluate_reconstruction`   Chamfer / F-score / normals against the target
    shape spaces      `shape_space.evaluate_shape_space`         training fidelity, held-out fits, code usage
    planar (Fig. 1)   `planar.evaluate_planar`                   mass length, where the mass lies

Each takes (datamodule, field, out_dir=None, title="", mesh: MeshSettings) and returns its metrics (numbers), and
writes its files (meshes, pictures, metrics.json) to out_dir. A new application registers its own with
`register_evaluator(DataModuleClass, fn)`. `mesh.prune_relative` (dropping faint pieces of the level set) is read
by the reconstruction evaluator only; `evaluate_run` refuses a non-zero value for any other, for every caller
(training callbacks, `src/evaluate.py`), in one line.
"""

from __future__ import annotations

from collections.abc import Callable

from deepcurrents.data.minimal import MinimalSurfaceData
from deepcurrents.data.planar import PlanarPairData
from deepcurrents.data.reconstruction import ReconstructionData
from deepcurrents.data.shape_space import ShapeSpaceData
from deepcurrents.errors import ConfigError
from deepcurrents.evaluation.minimal import evaluate_minimal
from deepcurrents.evaluation.planar import evaluate_planar
from deepcurrents.evaluation.reconstruction import evaluate_reconstruction
from deepcurrents.evaluation.settings import DEFAULT_MESH, MeshSettings
from deepcurrents.evaluation.shape_space import evaluate_shape_space

Evaluator = Callable[..., dict]
# (datamodule class, evaluator): the first class the datamodule is an instance of decides.
_EVALUATORS: list[tuple[type, Evaluator]] = [
    (ShapeSpaceData, evaluate_shape_space),
    (ReconstructionData, evaluate_reconstruction),
    (MinimalSurfaceData, evaluate_minimal),
    (PlanarPairData, evaluate_planar),
]
# The evaluators that read mesh.prune_relative; the others mesh with the paper's absolute δ alone.
_READS_PRUNE_RELATIVE: set[Evaluator] = {evaluate_reconstruction}


def register_evaluator(datamodule_class: type, evaluator: Evaluator, reads_prune_relative: bool = False) -> None:
    """Evaluate runs whose datamodule is a `datamodule_class` with `evaluator` (ahead of the built-in ones);
    reads_prune_relative: the evaluator passes mesh.prune_relative on to the meshing (else a non-zero one is refused)."""
    _EVALUATORS.insert(0, (datamodule_class, evaluator))
    if reads_prune_relative:
        _READS_PRUNE_RELATIVE.add(evaluator)


def evaluator_for(datamodule) -> Evaluator:
    """The evaluator of the datamodule's application (a clear error for a datamodule without one)."""
    for cls, fn in _EVALUATORS:
        if isinstance(datamodule, cls):
            return fn
    raise ConfigError(f"no evaluation for datamodule {type(datamodule).__name__}: register one with "
                      "deepcurrents.evaluation.register_evaluator")


def evaluate_run(datamodule, field, out_dir=None, title: str = "", mesh: MeshSettings = DEFAULT_MESH) -> dict:
    """Evaluate `field` with the evaluator of `datamodule`'s application (see the module docstring)."""
    evaluator = evaluator_for(datamodule)
    if mesh.prune_relative and evaluator not in _READS_PRUNE_RELATIVE:
        raise ConfigError(f"mesh.prune_relative={mesh.prune_relative:g}: the relative threshold is read by the "
                          f"reconstruction evaluator only, and this is a {type(datamodule).__name__} run; use 0")
    return evaluator(datamodule, field, out_dir, title, mesh)


__all__ = ["DEFAULT_MESH", "MeshSettings", "evaluate_run", "evaluator_for", "register_evaluator"]
