# @package _global_
# A faster-converging hand reconstruction on CPUs (issue 13): a documented departure from §5.2, not the paper.
# The paper's losses and data, with: a multiresolution feature grid and a 2 × 64 MLP instead of the RFF network,
# its levels switched on one by one over the first 2000 steps (model=grid_c2f; model=paper gives back the paper's
# network, model=grid the grid with all levels on), bf16 decoder products where the machine has fast bf16
# (precision=auto: AMX CPUs, bf16 GPUs; fp32 elsewhere, said at start), a quarter of the points per step
# (1000 + 1000 instead of 4000 + 4000), half of the current-loss points drawn near Σ with unbiased importance
# weights (data/importance.py), a warm-up + cosine schedule over max_steps instead of ×0.6 every 2000, a surface
# loss probed at ε ≈ 0.005 instead of 0.02 (f must drop by δ within ±0.005 of Σ: a jump half as wide), and the
# level s meshed at the mean of f over the target's area samples instead of over Γ (mesh.level=surface), at 256³
# near the level set (mesh.adaptive) instead of 128³, dropping pieces of it fainter than half its median |ω|.
# 15k steps take ~15-21 min on one core of an AMD EPYC (12-18 steps/s with the grid); on any machine a time
# can be given instead: budget.train_seconds=600 fits the cosine to those seconds (whichever of the two ends first).
# Written out rather than derived from recon_hand (whose StepLR keys would leak into the cosine schedule).
# Curves it was chosen from: docs/results.md § Time to quality. Other meshes: data.category=..., data.index=...
defaults:
  - override /data: reconstruction
  - override /objective: reconstruction
  - override /scheduler: cosine
  - override /model: grid_c2f   # measured: Σ→Σ* 0.00071 vs the paper's RFF network's 0.00177 at 600 s on hand 0
  - _self_
scheduler:
  total_seconds: ${budget.train_seconds}  # with a time budget the decay ends at it (or at max_steps, if sooner)
task_name: recon_hand_fast
data:
  category: hands
  index: 0
  points_per_step: 1000
  surface_points_per_step: 1000
  near_surface_fraction: 0.5    # measured: Chamfer 0.0025 vs 0.0040 at 600 s (docs/results.md § Time to quality)
  surface_eps: [0.0049, 0.0051] # measured with mesh.level=surface: 0.0013 vs 0.0025 at 600 s (same section)
mesh:
  level: surface                # the level set through the data: with a sharp jump the Γ rule is off by 0.0035
  resolution: 256               # measured: a jump sharper than a 128³ cell leaves marching cubes h/4 off (0.0021 vs 0.0007)
  adaptive: true                # 256³ only near the level set (the cost of ~128³ dense)
  prune_relative: 0.5           # drop pieces of the level set with median |ω| under half the whole's: measured, the
                                # sheets' median 1.09-1.18 on 12 shapes, a closed bubble the grid left inside a head
                                # 0.16 (at most 0.45); δ = 0.005 alone keeps it (docs/results.md § Table 1 with the grid)
model:
  precision: auto
optimizer:
  lr: 1.0e-3
  fused: true               # one fused Adam kernel (torch >= 2.4; same update): 5x faster over the grid's rows
trainer:
  max_steps: 15000
callbacks:
  checkpoint:
    every_n_train_steps: 1000
optimized_metric: chamfer_target_to_recon
