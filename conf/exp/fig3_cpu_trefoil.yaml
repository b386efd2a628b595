# @package _global_
# Figure 3's trefoil on 2 CPU cores (python src/figures.py fig3): minimal_trefoil cut to 1000 steps, lr ×0.6 every 350.
defaults:
  - minimal_trefoil
  - override /logger: csv
  - _self_
task_name: fig3_cpu_trefoil
trainer:
  max_steps: 1000
scheduler:
  step_size: 350
