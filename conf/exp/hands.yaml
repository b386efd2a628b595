# @package _global_
# §5.3 as published for hands (the shared settings: conf/exp/shape_space.yaml).
defaults:
  - shape_space
  - _self_
task_name: shape_space_hands
data:
  category: hands
