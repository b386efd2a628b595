# The §5.4 ablation rerun on the CPU fast preset (issue 13): does each component still matter when training is
# fast? Five jobs on one hand, each `exp=recon_hand_fast` with one removal (conf/ablation/):
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon_fast
# Each job is the preset's full schedule (15k steps of 1000 + 1000 points; ~20-25 min on 2 CPU cores with AMX).
# Then the table and the picture grid:  python src/ablation_table.py multirun/recon_ablation_fast/<time>
# Measured at budget.train_seconds=480 (EPYC, fp32, docs/results.md): no RFF and no surface loss fail, ReLU is worse,
# boundary weighting does not help at that budget (1666 steps each: 0.0021 with it, 0.0018 without).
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
