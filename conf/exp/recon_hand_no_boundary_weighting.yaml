# @package _global_
# §5.4 ablation on the hand: w_x = 1 for every sample (no Gaussian weighting near Γ).
defaults:
  - recon_hand
  - /ablation: no_boundary_weighting
  - _self_
task_name: recon_hand_no_boundary_weighting
