# @package _global_
# The heads shape space at the 2-core time budget of hands_fast (same network, batch, schedule; see hands_fast.yaml).
defaults:
  - hands_fast
  - _self_
task_name: shape_space_heads_fast
data:
  category: heads
  num_loops: 1
