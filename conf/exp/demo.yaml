# @package _global_
# `make demo-disk`: a short minimal-surface run on 2 CPU cores (a few minutes) that writes a
# checkpoint, mesh.ply and surface.png of the disk spanning a circle.
defaults:
  - override /boundary: circle
  - override /logger: csv
task_name: demo
trainer:
  max_steps: 600
scheduler:
  step_size: 200
mesh:
  resolution: 96
  mass_samples: 65536
