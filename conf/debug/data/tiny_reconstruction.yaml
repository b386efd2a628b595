# @package _global_
# debug=tiny with data=reconstruction (selected by train.yaml's defaults list).
data:
  points_per_step: 256
  surface_points_per_step: 256
eval:
  samples: 2000
