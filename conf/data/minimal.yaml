# Minimal surfaces (§5.1): uniform samples of U every step; Γ is the run's boundary group.
# Every setting, its default, its bound and what it does: src/deepcurrents/config/data.py (MinimalData).
defaults:
  - /data_settings/minimal@_here_
  - _self_
_target_: deepcurrents.data.minimal.MinimalSurfaceData
boundary: ${boundary}
seed: ${seed}
