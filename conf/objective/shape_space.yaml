# The shape-space objective: §5.3's current loss (anisotropic metric) + surface loss, plus two optional terms
# weighed by loss_weights: interpolant_mass (on when data.interpolant_points > 0) and code_norm (code_penalty).
_target_: deepcurrents.objectives.ShapeSpaceObjective
surface_loss: true              # false: the "no surface loss" ablation (§5.4)
margin: 0.01                    # δ of the surface loss
code_penalty: false             # true: add code_norm = E|z|² (DeepSDF's code prior; the paper has none)
