# @package _global_
# §5.1 as published: 1e5 steps, Adam 5e-4 ×0.6 every 10k, 4096 uniform samples per step.
defaults:
  - override /boundary: trefoil
task_name: minimal_trefoil
trainer:
  max_steps: 100000
