_target_: deepcurrents.data.minimal.MinimalSurfaceData
boundary: ${boundary}
points_per_step: 4096       # uniform samples of U per step (paper: 4096)
domain: [-1.0, 1.0]         # U = [lo, hi]³
seed: ${seed}
near_boundary_fraction: 0.0     # importance sampling (not the paper's): share of U samples drawn near Γ, reweighted
near_boundary_radius: 0.05      #   to keep the loss unbiased (deepcurrents/data/importance.py); 0 = uniform (paper)
