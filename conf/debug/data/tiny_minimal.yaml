# @package _global_
# debug=tiny with data=minimal (selected by train.yaml's defaults list).
data:
  points_per_step: 256
