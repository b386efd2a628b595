# @package _global_
# Figure 4 on 2 CPU cores (python src/figures.py fig4): hand 0 of recon_hand_quick cut to 300 steps.
defaults:
  - recon_hand_quick
  - _self_
task_name: fig4_cpu
trainer:
  max_steps: 300
scheduler:
  step_size: 100
callbacks:
  surface:
    every_n_steps: 0        # no intermediate meshes
mesh:
  resolution: 96
