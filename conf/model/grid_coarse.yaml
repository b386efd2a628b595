# The grid with 8 levels from 16 to 128 cells per axis instead of 12 up to 512 (`exp=minimal_fast`): a minimal
# surface is a smooth sheet, and the fine levels only add ripples to it (docs/results.md § Time to quality).
# The levels live in their own encoding config so that an ablation replacing the encoding replaces them too.
defaults:
  - grid
  - override encoding: grid_coarse
  - _self_
