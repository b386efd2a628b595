# Figure 1: the signed point pair δ_end − δ_start in the plane and uniform samples of U = [lo, hi]².
# Every setting, its default, its bound and what it does: src/deepcurrents/config/data.py (PlanarData).
defaults:
  - /data_settings/planar@_here_
  - _self_
_target_: deepcurrents.data.planar.PlanarPairData
seed: ${seed}
