# @package _global_
# §5.4 ablation on the hand: current loss only (no surface hinge loss).
defaults:
  - recon_hand
  - /ablation: no_surface_loss
  - _self_
task_name: recon_hand_no_surface_loss
