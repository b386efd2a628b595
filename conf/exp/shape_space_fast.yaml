# @package _global_
# The shape-space recipe for 2 CPU cores, trained for a time budget: a documented departure from §5.3, shared by
# hands_fast, heads_fast, feet_fast, torsos_fast, hands_demo and stitch_space (alone: the hands). hands_cpu's network
# and shapes with recon_hand_fast's sampling and schedule, plus an interpolant regulariser and the loops' frame; the
# augmentation and losses are the paper's. Written out rather than derived from hands.yaml (whose StepLR keys would
# leak into the cosine schedule). Then: python src/interpolate.py ckpt=<run>/checkpoints/last.ckpt
defaults:
  - override /data: shape_space
  - override /model: shape_space
  - override /logger: csv
  - override /objective: shape_space
  - override /scheduler: cosine
  - _self_
task_name: shape_space_fast
num_threads: 1                  # one thread runs a step faster than two on a shared 2-core machine
budget:
  train_seconds: 7200           # 2 h of training (evaluations excluded); the cosine decay ends there
scheduler:
  total_seconds: ${budget.train_seconds}
  warmup_steps: 100
data:
  category: hands
  num_shapes: 8                 # shapes 0..7 (8..99 held out): more shapes fit each one worse in the time budget
  shapes_per_batch: 4
  points_per_shape: 1000
  surface_points_per_shape: 1000
  near_surface_fraction: 0.5
  surface_eps: [0.0199, 0.0201] # the paper's: recon_hand_fast's sharper 0.005 fits augmented shapes far worse
  interpolant_points: 250       # per mesh: one code/loop mixture with its partner in the batch
  interpolant_start_step: 1500  # not from step 0: on from the start it collapses every shape onto its wrist's disk
  num_workers: 1                # one worker augments while the main process trains
eval:
  samples: 20000
  train_shapes: all
  heldout_shapes: [8, 9, 10, 11]
  fit_steps: 200
  fit_init: best_training       # a held-out fit starts nearer its shape than from the mean code
  code_usage_pairs: [[0, 3], [1, 5]]
loss_weights:
  interpolant_mass: 0.1
model:
  precision: auto
  encoding:
    num_frequencies: 256        # 512 features
  width: 128
  hidden_layers: 3              # 3 x 128 for every category; hands_fast.yaml goes one layer deeper
  latent_dim: 64
  boundary_channels: 64
  frame: loops                  # x in its loops' rigid frame: the augmentation's rotations and shifts need no learning
optimizer:
  lr: 1.0e-3
trainer:
  max_steps: 200000             # the time budget ends the run first
  log_every_n_steps: 10
callbacks:
  checkpoint:
    every_n_train_steps: 250
mesh:
  resolution: 96
optimized_metric: chamfer_target_to_recon
