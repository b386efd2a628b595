# @package _global_
# §5.3 as published, the settings every category shares: one shape space over the category, batches of 8 augmented
# meshes × 4000 points, 300k steps, Adam 4e-4 ×0.5 every 60k, identity codes and boundary codes of size 256.
# exp=hands (hands.yaml) and exp=heads|feet|torsos (rows of deepcurrents/config/experiments.py) set the category
# over it; the loop count comes from the prepared category (alone it runs data/shape_space.yaml's category, hands).
defaults:
  - override /data: shape_space
  - override /model: shape_space
  - override /objective: reconstruction
task_name: shape_space
data:
  num_shapes: 96              # meshes 96..99 are held out (fitting unseen shapes)
  shapes_per_batch: 8
  points_per_shape: 4000
  surface_points_per_shape: 4000
  num_workers: 4              # augmentation in DataLoader workers
eval:
  heldout_shapes: [96, 97, 98, 99]  # fitted by code optimisation at the end (network frozen)
  fit_steps: 500
model:
  latent_dim: 256
optimizer:
  lr: 4.0e-4
scheduler:
  step_size: 60000
  gamma: 0.5
trainer:
  max_steps: 300000
callbacks:
  checkpoint:
    every_n_train_steps: 5000
optimized_metric: chamfer_target_to_recon
