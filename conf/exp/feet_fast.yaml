# @package _global_
# The feet shape space at the 2-core time budget of hands_fast (same batch and schedule, 3 x 128; see hands_fast.yaml).
defaults:
  - hands_fast
  - _self_
task_name: shape_space_feet_fast
data:
  category: feet
  num_loops: 1
model:
  hidden_layers: 3              # measured with 3 x 128; hands_fast's 4 x 128 not yet run for this category
