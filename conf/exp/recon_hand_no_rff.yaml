# @package _global_
# §5.4 ablation on the hand: no random Fourier features (x goes straight into the MLP).
defaults:
  - recon_hand
  - /ablation: no_rff
  - _self_
task_name: recon_hand_no_rff
