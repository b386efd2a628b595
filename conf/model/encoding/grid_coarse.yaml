# The grid encoding with 8 levels from 16 to 128 cells per axis (model=grid_coarse).
defaults:
  - grid
  - _self_
levels: 8
max_resolution: 128
