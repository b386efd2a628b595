# The shape-space objective: §5.3's current loss (anisotropic metric) + surface loss, plus two optional terms
# weighed by loss_weights: interpolant_mass (on when data.interpolant_points > 0) and code_norm (code_penalty).
# Its settings (surface_loss, margin, code_penalty), their defaults and bounds: src/deepcurrents/config/objective.py.
defaults:
  - /objective_settings/shape_space@_here_
  - _self_
_target_: deepcurrents.objectives.ShapeSpaceObjective
