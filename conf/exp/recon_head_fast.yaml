# @package _global_
# recon_hand_fast on a prepared head (a documented departure from §5.2: see recon_hand_fast.yaml).
defaults:
  - recon_hand_fast
  - _self_
task_name: recon_head_fast
data:
  category: heads
