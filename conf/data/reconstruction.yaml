# Single-surface reconstruction (§5.2): one target mesh, fresh samples of U and of Σ every step.
# Every setting, its default, its bound and what it does: src/deepcurrents/config/data.py (ReconstructionData);
# here only what comes from the run.
defaults:
  - /data_settings/reconstruction@_here_
  - _self_
_target_: deepcurrents.data.reconstruction.ReconstructionData
root: ${paths.data_dir}/prepared  # prepared categories (python -m data_prep)
seed: ${seed}
