# @package _global_
# The torsos shape space at the 2-core CPU budget of hands_cpu (same network, batch, schedule; see hands_cpu.yaml).
defaults:
  - hands_cpu
  - _self_
task_name: shape_space_torsos_cpu
data:
  category: torsos
  num_loops: 5
