# @package _global_
# Figure 5 on 2 CPU cores (python src/figures.py fig5): hands_cpu cut to 500 steps, no held-out fits.
defaults:
  - hands_cpu
  - _self_
task_name: fig5_cpu
trainer:
  max_steps: 500
scheduler:
  step_size: 170
eval:
  heldout_shapes: []
