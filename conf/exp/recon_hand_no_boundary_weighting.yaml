# @package _global_
# §5.4 ablation on the hand: w_x = 1 for every sample (no Gaussian weighting near Γ).
defaults:
  - recon_hand
  - _self_
task_name: recon_hand_no_boundary_weighting
data:
  boundary_weighted_fraction: 0.0
