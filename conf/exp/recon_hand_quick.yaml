# @package _global_
# A CPU-sized hand reconstruction (2 cores): the paper's losses, network and data, a shorter schedule
# (lr ×0.6 every 300 of 1000 steps), and the surface meshed every 250 steps.
defaults:
  - recon_hand
  - override /logger: csv
  - _self_
task_name: recon_hand_quick
trainer:
  max_steps: 1000
  log_every_n_steps: 10
scheduler:
  step_size: 300
callbacks:
  checkpoint:
    every_n_train_steps: 250
  surface:
    every_n_steps: 250
