# @package _global_
# The heads shape space at the 2-core CPU budget of hands_cpu (same network, batch, schedule; see hands_cpu.yaml).
defaults:
  - hands_cpu
  - _self_
task_name: shape_space_heads_cpu
data:
  category: heads
  num_loops: 1
