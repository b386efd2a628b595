# @package _global_
# A hand shape space as one template hand deformed per shape (a departure from §5.3, after DIF-Net and NPMs):
# hands_fast's data, schedule and evaluation with model=shape_space_template; the loops are correspondences
# (loss_weights.loop_correspondence: D carries each hand's loops onto the mean loops).
# Then: python src/interpolate.py ckpt=<run>/checkpoints/last.ckpt (interpolants are morphs of the template)
defaults:
  - hands_fast
  - override /model: shape_space_template
  - _self_
task_name: shape_space_hands_template
loss_weights:
  loop_correspondence: 1.0
