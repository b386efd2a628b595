# @package _global_
# A hand shape space for 2 CPU cores, trained for a time budget: a documented departure from §5.3.
# The shared 2-core recipe of shape_space_fast.yaml (read it: points, sampling, schedule, interpolant regulariser,
# the loops' frame) with the network one layer deeper, 4 x 128, tried on the hands only.
# Then: python src/interpolate.py ckpt=<run>/checkpoints/last.ckpt
defaults:
  - shape_space_fast
  - _self_
task_name: shape_space_hands_fast
model:
  hidden_layers: 4              # one layer deeper: a lower training error on the hands, the held-out error level
