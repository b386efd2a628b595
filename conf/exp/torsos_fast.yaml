# @package _global_
# The torsos shape space on the shared 2-core recipe (3 x 128, time budget; see shape_space_fast.yaml).
defaults:
  - shape_space_fast
  - _self_
task_name: shape_space_torsos_fast
data:
  category: torsos
  num_loops: 5
