# The hand shape space at the fast preset with and without the interpolant regulariser, as one Hydra
# multirun of 2 jobs (each the preset's 2-h time budget; docs/results.md ran them at budget.train_seconds=3000):
#   python src/train.py -m --config-dir sweeps --config-name ablation_shape_space_fast
#   python src/collect_results.py multirun/shape_space_ablation_fast/<time>
defaults:
  - train
  - override /exp: hands_fast
  - _self_
task_name: shape_space_ablation_fast
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      ablation: full,no_interpolant_mass
