# Current loss with the anisotropic metric B_x = w_x(I - n nᵀ) (eqs. 22-23) + surface hinge loss (eq. 24).
# Its settings (surface_loss, margin), their defaults and bounds: src/deepcurrents/config/objective.py.
defaults:
  - /objective_settings/reconstruction@_here_
  - _self_
_target_: deepcurrents.objectives.ReconstructionObjective
