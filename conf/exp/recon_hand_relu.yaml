# @package _global_
# §5.4 ablation on the hand: ReLU instead of softplus in the MLP.
defaults:
  - recon_hand
  - /ablation: relu
  - _self_
task_name: recon_hand_relu
