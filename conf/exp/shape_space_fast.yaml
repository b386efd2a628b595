# @package _global_
# The shape-space recipe for 2 CPU cores, trained for a time budget (issue 14): a documented departure from §5.3,
# shared by hands_fast (one layer deeper), heads_fast, feet_fast, torsos_fast, hands_demo and stitch_space; alone it
# trains the hands at 3 x 128. hands_cpu's network (3 x 128) and 8 training shapes, with what the time-to-quality
# work (issue 13) found for single shapes: a quarter of the paper's points per mesh, half of the current-loss points
# drawn near each augmented mesh (unbiased importance weights), lr 1e-3 with warm-up + cosine fitted to the time
# budget, bf16 where the CPU has fast bf16 (precision=auto). Added: the interpolant regulariser (the Euclidean mass
# of random code / loop mixtures of the batch, weight 0.1, from step 1500; ablation=no_interpolant_mass removes it),
# and the field reads points and loops in the rigid frame of its loops (model.frame=loops), so that the
# augmentation's rotations and shifts need not be learnt. The §5.3 augmentation and losses are the paper's.
# Evaluated at the end on every training shape, 4 held-out shapes and the code usage / interpolant sharpness of
# pairs (0, 3) and (1, 5). Then: python src/interpolate.py ckpt=<run>/checkpoints/last.ckpt
# Written out rather than derived from hands.yaml (whose StepLR keys would leak into the cosine schedule).
defaults:
  - override /data: shape_space
  - override /model: shape_space
  - override /logger: csv
  - override /objective: shape_space
  - override /scheduler: cosine
  - _self_
task_name: shape_space_fast
num_threads: 1                  # measured: 1 thread ~3x faster per step than 2 on a shared 2-core machine
budget:
  train_seconds: 7200           # 2 h of training (evaluations excluded); the cosine decay ends there
scheduler:
  total_seconds: ${budget.train_seconds}
  warmup_steps: 100
data:
  category: hands
  num_loops: 1
  num_shapes: 8                 # shapes 0..7 (8..99 held out); hands at 2 h, 16: training 0.013 vs 0.007,
                                # held-out 0.024 vs 0.028
  shapes_per_batch: 4
  points_per_shape: 1000
  surface_points_per_shape: 1000
  near_surface_fraction: 0.5
  surface_eps: [0.0199, 0.0201] # the paper's; measured at 50 min: recon_hand_fast's 0.005 gives 0.030 vs 0.0087
  interpolant_points: 250       # per mesh: one code/loop mixture with its partner in the batch
  interpolant_start_step: 1500  # measured: from step 0 (weight 1) every shape collapsed onto its wrist's disk
  num_workers: 1                # one worker augments while the main process trains
  eval_samples: 20000
  eval_shapes: all
  heldout_shapes: [8, 9, 10, 11]
  fit_steps: 200
  fit_init: best_training       # measured, 2-h checkpoints: held-out 0.0301 -> 0.0285 (8 hands), 0.0239 -> 0.0228
  code_usage_pairs: [[0, 3], [1, 5]]
loss_weights:
  interpolant_mass: 0.1
model:
  precision: auto
  encoding:
    num_frequencies: 256        # 512 features
  width: 128
  hidden_layers: 3              # every category was measured with 3 x 128; hands_fast.yaml goes one layer deeper
  latent_dim: 64
  boundary_channels: 64
  frame: loops                  # measured: 50 min 0.0087 vs 0.034 (world coordinates, docs/results.md)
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
