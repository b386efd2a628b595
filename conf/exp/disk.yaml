# @package _global_
# `make disk`: a short minimal-surface run on 2 CPU cores (a few minutes) that writes a
# checkpoint, mesh.ply and surface.png of the disk spanning a circle.
defaults:
  - override /boundary: circle
  - override /logger: csv
task_name: disk
trainer:
  max_steps: 600
scheduler:
  step_size: 200
mesh:
  resolution: 96
  mass_samples: 65536
