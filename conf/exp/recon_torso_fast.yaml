# @package _global_
# recon_hand_fast on a prepared torso (a documented departure from §5.2: see recon_hand_fast.yaml).
defaults:
  - recon_hand_fast
  - _self_
task_name: recon_torso_fast
data:
  category: torsos
