# @package _global_
# The torsos shape space at the 2-core time budget of hands_fast (same batch and schedule, 3 x 128; see
# hands_fast.yaml).
defaults:
  - hands_fast
  - _self_
task_name: shape_space_torsos_fast
data:
  category: torsos
  num_loops: 5
model:
  hidden_layers: 3              # measured with 3 x 128; hands_fast's 4 x 128 not yet run for this category
