# @package _global_
# §5.3 as published for torsos (the shared settings: conf/exp/shape_space.yaml).
defaults:
  - shape_space
  - _self_
task_name: shape_space_torsos
data:
  category: torsos
  num_loops: 5
