_target_: deepcurrents.data.minimal.MinimalSurfaceData
boundary: ${boundary}
points_per_step: 4096       # uniform samples of U per step (paper: 4096)
domain: [-1.0, 1.0]         # U = [lo, hi]³
seed: ${seed}
