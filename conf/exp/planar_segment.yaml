# @package _global_
# Figure 1, left: the current between two points under the Euclidean metric converges to the straight
# segment (mass-derived length → |b − a| = 0.8).
defaults:
  - override /model: planar
  - override /data: planar
  - override /objective: planar
  - override /logger: csv
task_name: planar_segment
trainer:
  max_steps: 2000
scheduler:
  step_size: 600
