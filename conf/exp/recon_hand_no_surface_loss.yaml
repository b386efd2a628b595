# @package _global_
# §5.4 ablation on the hand: current loss only (no surface hinge loss).
defaults:
  - recon_hand
  - _self_
task_name: recon_hand_no_surface_loss
objective:
  surface_loss: false
