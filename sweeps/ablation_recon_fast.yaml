# The §5.4 ablation rerun on the CPU fast preset (issue 13): does each component still matter when training is
# fast? Five jobs on one hand, each `exp=recon_hand_fast` with one removal (conf/ablation/):
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon_fast
# Each job is the preset's full schedule (15k steps of 1000 + 1000 points; ~15-21 min on one EPYC core with the grid).
# Then the table and the picture grid:  python src/ablation_table.py multirun/recon_ablation_fast/<time>
# Measured at budget.train_seconds=480 (EPYC, fp32, docs/results.md § The §5.4 ablation with the grid preset): no
# encoding and no surface loss fail, ReLU is 4.4x worse, boundary weighting does not help at that budget (0.00067
# without, 0.00074 with; the same with the earlier RFF preset on three seeds).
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
