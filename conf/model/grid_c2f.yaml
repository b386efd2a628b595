# The grid with its levels switched on one by one over the first 2000 steps (`exp=recon_*_fast`): it helps the
# reconstructions, not the disk (a mass jump as each level arrives; docs/results.md § Time to quality).
# The setting lives in its own encoding config so that an ablation replacing the encoding replaces it too.
defaults:
  - grid
  - override encoding: grid_c2f
  - _self_
