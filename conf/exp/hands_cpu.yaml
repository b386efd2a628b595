# @package _global_
# A hand shape space sized for 2 CPU cores: 8 hands, 4 augmented hands × 1500 + 1500 points per step, a smaller
# network (512 Fourier features, 3 × 128 softplus, codes of 64) and a short schedule (lr 1e-3 ×0.5 every 600 of
# 2000 steps). The augmentation and losses are the paper's.
# Then: python src/interpolate.py ckpt=<run>/checkpoints/last.ckpt
defaults:
  - hands
  - override /logger: csv
  - _self_
task_name: shape_space_hands_cpu
num_threads: 1                  # one thread runs a step faster than two on a shared 2-core machine
data:
  num_shapes: 8                 # hands 0..7 (8..99 held out)
  shapes_per_batch: 4
  points_per_shape: 1500
  surface_points_per_shape: 1500
  num_workers: 1                # one worker augments while the main process trains
eval:
  samples: 20000
  train_shapes: [0, 3]          # two distinct poses of the 8
  heldout_shapes: [8]           # an unseen hand, its code fitted with the network frozen
  fit_steps: 200
model:
  encoding:
    num_frequencies: 256        # 512 features
  width: 128
  hidden_layers: 3
  latent_dim: 64
  boundary_channels: 64
optimizer:
  lr: 1.0e-3
scheduler:
  step_size: 600
  gamma: 0.5
trainer:
  max_steps: 2000
  log_every_n_steps: 10
callbacks:
  checkpoint:
    every_n_train_steps: 250
mesh:
  resolution: 96
