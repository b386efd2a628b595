# @package _global_
# Figure 6 on 2 CPU cores (python src/figures.py fig6, with ablation=NAME): recon_hand_quick with hands_cpu's
# smaller network (512 Fourier features, 3 × 128) cut to 150 steps, so that five runs fit in minutes.
defaults:
  - recon_hand_quick
  - _self_
task_name: fig6_cpu
model:
  encoding:
    num_frequencies: 256
  width: 128
  hidden_layers: 3
trainer:
  max_steps: 150
scheduler:
  step_size: 50
callbacks:
  surface:
    every_n_steps: 0        # no intermediate meshes
mesh:
  resolution: 96
