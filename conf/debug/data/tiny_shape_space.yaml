# @package _global_
# debug=tiny with data=shape_space (selected by train.yaml's defaults list): 3 training meshes, 2 per batch, no
# held-out fits and no code-usage pairs unless asked for.
data:
  num_shapes: 3
  shapes_per_batch: 2
  points_per_shape: 128
  surface_points_per_shape: 128
  num_workers: 0
eval:
  samples: 2000
  train_shapes: [0]
  heldout_shapes: []
  code_usage_pairs: []
model:
  latent_dim: 8
  boundary_channels: 8
