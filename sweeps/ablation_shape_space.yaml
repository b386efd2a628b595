# The §5.4 ablations for a shape space (hands): the full model, then without random Fourier features, without
# the surface loss, without boundary weighting, and with ReLU, as one Hydra multirun of 5 jobs.
#   python src/train.py -m --config-dir sweeps --config-name ablation_shape_space         # paper length: GPU
#   python src/train.py -m --config-dir sweeps --config-name ablation_shape_space \
#       exp=hands_cpu trainer.max_steps=500                                              # CPU-sized
#   python src/collect_results.py multirun/shape_space_ablation/<time>
defaults:
  - train
  - override /exp: hands
  - _self_
task_name: shape_space_ablation
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      ablation: full,no_rff,no_surface_loss,no_boundary_weighting,relu
