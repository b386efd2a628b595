# The grid encoding with its levels switched on one by one over the first 2000 steps (model=grid_c2f).
defaults:
  - grid
  - _self_
coarse_to_fine_steps: 2000
