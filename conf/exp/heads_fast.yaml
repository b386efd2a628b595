# @package _global_
# The heads shape space on the shared 2-core recipe (3 x 128, time budget; see shape_space_fast.yaml).
defaults:
  - shape_space_fast
  - _self_
task_name: shape_space_heads_fast
data:
  category: heads
  num_loops: 1
