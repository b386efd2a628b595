# @package _global_
# §5.2 as published, on a prepared foot: 10k steps, Adam 1e-3 ×0.6 every 2000, 4000 + 4000 points per step.
defaults:
  - recon_hand
  - _self_
task_name: recon_foot
data:
  category: feet
