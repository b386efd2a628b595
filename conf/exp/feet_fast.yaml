# @package _global_
# The feet shape space at the 2-core time budget of hands_fast (same network, batch, schedule; see hands_fast.yaml).
defaults:
  - hands_fast
  - _self_
task_name: shape_space_feet_fast
data:
  category: feet
  num_loops: 1
