# The §5.4 ablation rerun on the CPU fast preset: does each component still matter when training is fast?
# Five jobs on one hand, each `exp=recon_hand_fast` with one removal (conf/ablation/), each the preset's full
# schedule (15k steps of 1000 + 1000 points; docs/results.md ran them at budget.train_seconds=480):
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon_fast
# Then the table and the picture grid:  python src/ablation_table.py multirun/recon_ablation_fast/<time>
defaults:
  - train
  - override /exp: recon_hand_fast
  - _self_
task_name: recon_ablation_fast
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      ablation: full,no_rff,no_surface_loss,no_boundary_weighting,relu
