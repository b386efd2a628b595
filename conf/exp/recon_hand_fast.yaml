# @package _global_
# A faster-converging hand reconstruction on CPUs: a documented departure from §5.2 (docs/results.md § Time to
# quality). The paper's losses and data with a coarse-to-fine grid and 2 × 64 MLP (model=paper: the RFF network),
# bf16 where fast (precision=auto), 1000 + 1000 points, warm-up + cosine; the other changes say why below. A time
# instead of 15k steps: budget.train_seconds=600 (whichever ends first). Other meshes: data.category=..., data.index=...
# Written out rather than derived from recon_hand (whose StepLR keys would leak into the cosine schedule).
defaults:
  - override /data: reconstruction
  - override /objective: reconstruction
  - override /scheduler: cosine
  - override /model: grid_c2f   # the grid, levels on one by one: converges faster than the paper's RFF network
  - _self_
scheduler:
  total_seconds: ${budget.train_seconds}  # with a time budget the decay ends at it (or at max_steps, if sooner)
task_name: recon_hand_fast
data:
  category: hands
  index: 0
  points_per_step: 1000
  surface_points_per_step: 1000
  near_surface_fraction: 0.5    # half the current-loss points near Σ, with unbiased importance weights
  surface_eps: [0.0049, 0.0051] # f must drop by δ within ±0.005 of Σ (paper: 0.02): a sharper surface
mesh:
  level: surface                # s = mean f over the target's area samples: with a sharp jump the Γ rule misses it
  resolution: 256               # a jump sharper than a 128³ cell would leave marching cubes off the surface
  adaptive: true                # 256³ only near the level set (the cost of ~128³ dense)
  prune_relative: 0.5           # drop pieces with median |ω| under half the whole's: faint closed bubbles δ alone keeps
  level_blend_radius: 0.05      # near Γ the level follows f along the curve: one level s leaves the sheet there
model:
  precision: auto
optimizer:
  lr: 1.0e-3
  fused: true               # one fused Adam kernel (torch >= 2.4; same update): much faster over the grid's rows
trainer:
  max_steps: 15000
callbacks:
  checkpoint:
    every_n_train_steps: 1000
optimized_metric: chamfer_target_to_recon
