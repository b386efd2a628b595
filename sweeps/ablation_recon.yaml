# The §5.4 / Figure 6 ablation on one hand, as one Hydra multirun (5 jobs, run one after another):
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon
# At the paper's schedule (10k steps) this needs a GPU; a CPU-sized version of the same sweep:
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon \
#       trainer.max_steps=300 scheduler.step_size=100 mesh.resolution=96
# Then the table and the picture grid:  python src/ablation_table.py multirun/recon_ablation/<time>
defaults:
  - train
  - override /exp: recon_hand   # the full model; the sweep below applies each ablation to it
  - _self_
task_name: recon_ablation
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      ablation: full,no_rff,no_surface_loss,no_boundary_weighting,relu
