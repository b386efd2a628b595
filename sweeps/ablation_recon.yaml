# The §5.4 / Figure 6 ablation on one hand, as one Hydra multirun (5 jobs, run one after another):
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon
# At the paper's schedule (10k steps) this needs a GPU; a CPU-sized version of the same sweep:
#   python src/train.py -m --config-dir sweeps --config-name ablation_recon \
#       trainer.max_steps=300 scheduler.step_size=100 mesh.resolution=96
# Then the table and the picture grid:  python src/ablation_table.py multirun/recon_ablation/<time>
defaults:
  - train
  - /exp: recon_hand          # the full model; the sweep below swaps in each ablation
  - _self_
task_name: recon_ablation
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      exp: recon_hand,recon_hand_no_rff,recon_hand_no_surface_loss,recon_hand_no_boundary_weighting,recon_hand_relu
