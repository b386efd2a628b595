# @package _global_
# debug=tiny: any experiment shrunk to 3 steps of a 16-wide network with a coarse mesh, seconds on a CPU: a smoke
# test of the whole pipeline (train, evaluate, export), used by the tests and `python src/figures.py fig1 preset=tiny`.
# Its numbers and pictures mean nothing. The sample counts per data group: conf/debug/data/tiny_<data>.yaml;
# the RFF's feature count: conf/debug/encoding/tiny_rff.yaml (a grid keeps its levels).
defaults:
  - override /logger: none
model:
  width: 16
  hidden_layers: 2
trainer:
  max_steps: 3
  enable_progress_bar: false
mesh:
  resolution: 24
  mass_samples: 1024
