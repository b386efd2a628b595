# @package _global_
# §5.2 as published, on a prepared hand: 10k steps, Adam 1e-3 ×0.6 every 2000, 4000 + 4000 points per step.
# Another mesh: data.index=7, or data.category=heads (exp=recon_head|recon_foot|recon_torso: deepcurrents/config/experiments.py).
defaults:
  - override /data: reconstruction
  - override /objective: reconstruction
task_name: recon_hand
data:
  category: hands
  index: 0
optimizer:
  lr: 1.0e-3
scheduler:
  step_size: 2000
  gamma: 0.6
trainer:
  max_steps: 10000
callbacks:
  checkpoint:
    every_n_train_steps: 500
optimized_metric: chamfer_target_to_recon
