# @package _global_
# The torsos shape space at the 2-core time budget of hands_fast (same network, batch, schedule; see hands_fast.yaml).
defaults:
  - hands_fast
  - _self_
task_name: shape_space_torsos_fast
data:
  category: torsos
  num_loops: 5
