"""What each application's objective may be set to: one typed settings class per objective, written once
(torch-free). The ConfigStore holds their defaults as `objective_settings/<option>` (`config.store`), which
conf/objective/<option>.yaml composes under its `_target_`; the objectives take their keyword defaults from the same
instances; validation checks `objective.*` by the objective's class (`SETTINGS_OF_TARGET`). The minimal and planar
objectives have no settings beyond their metric.
"""

from __future__ import annotations

from dataclasses import dataclass

from deepcurrents.config.rules import POSITIVE, SWITCH
from deepcurrents.config.settings import setting

# The surface loss of eq. 24: the margin δ that f must drop by across Σ. A converged current jumps by
# 4π·scale ≈ 0.0126 across Σ (scale 1e-3), so δ = 0.01 is reachable.
PAPER_SURFACE_MARGIN = 0.01


@dataclass(frozen=True)
class ReconstructionObjective:
    """§5.2: the current loss with the anisotropic metric (eqs. 22-23) and the surface hinge loss (eq. 24)."""

    surface_loss: bool = setting(True, SWITCH, "the surface loss (false: the §5.4 \"no surface loss\" ablation)")
    margin: float = setting(PAPER_SURFACE_MARGIN, POSITIVE, "δ of the surface loss")


@dataclass(frozen=True)
class ShapeSpaceObjective(ReconstructionObjective):
    """§5.3: the reconstruction objective per mesh, plus the optional interpolant mass and code norm (weighed by
    loss_weights)."""

    code_penalty: bool = setting(False, SWITCH, "add code_norm = E|z|² (DeepSDF's code prior; the paper has none)")


# The settings class of each objective option that has settings (conf/objective/<option>.yaml).
OBJECTIVE_SETTINGS = {"reconstruction": ReconstructionObjective, "shape_space": ShapeSpaceObjective}
# ... and of each objective class, by its `_target_`.
SETTINGS_OF_TARGET = {"deepcurrents.objectives.ReconstructionObjective": ReconstructionObjective,
                      "deepcurrents.objectives.ShapeSpaceObjective": ShapeSpaceObjective}
