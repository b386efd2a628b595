# The grid with its levels switched on one by one over the first 2000 steps (issue 13; `exp=recon_*_fast`):
# measured on hand 0, two seeds, 600 s: Σ→Σ* 0.00071 / 0.00071 against 0.00078 / 0.00074 with all levels on from
# the start (docs/results.md § Time to quality). On the disk it does not help (a mass jump as each level arrives).
# The setting lives in its own encoding config so that an ablation replacing the encoding replaces it too.
defaults:
  - grid
  - override encoding: grid_c2f
  - _self_
