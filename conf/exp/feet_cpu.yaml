# @package _global_
# The feet shape space at the 2-core CPU budget of hands_cpu (same network, batch, schedule; see hands_cpu.yaml).
defaults:
  - hands_cpu
  - _self_
task_name: shape_space_feet_cpu
data:
  category: feet
  num_loops: 1
