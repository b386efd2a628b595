# @package _global_
# §5.3 as published for heads (the shared settings: conf/exp/shape_space.yaml).
defaults:
  - shape_space
  - _self_
task_name: shape_space_heads
data:
  category: heads
  num_loops: 1
