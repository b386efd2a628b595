# A shape space as one template deformed per shape (a departure from §5.3, after DIF-Net): f = T(y + D(y | c)) + e(y | c)
# with the auto-decoder's codes and boundary encoders as c (shape_space.yaml); ∇f by autograd.
defaults:
  - shape_space
  - _self_
_target_: deepcurrents.models.template_field.TemplateShapeSpaceField
frame: loops                # the category's mean loops are the template's boundary
grad: autograd              # ∇f passes through D's Jacobian: no closed form
deformation_frequencies: 64 # the deformation network's Fourier features (sin and cos of each)
deformation_sigma: 1.0      # smooth beside the template's features, which carry the detail
deformation_width: 64
deformation_layers: 2
