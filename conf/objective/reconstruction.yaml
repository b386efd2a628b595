# Current loss with the anisotropic metric B_x = w_x(I - n nᵀ) (eqs. 22-23) + surface hinge loss (eq. 24).
_target_: deepcurrents.objectives.ReconstructionObjective
surface_loss: true              # false: the "no surface loss" ablation (§5.4)
margin: 0.01                    # δ of the surface loss
