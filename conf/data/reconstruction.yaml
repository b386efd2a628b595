# Single-surface reconstruction (§5.2): one target mesh, fresh samples of U and of Σ every step.
_target_: deepcurrents.data.reconstruction.ReconstructionData
root: ${paths.data_dir}/prepared  # prepared categories (python -m data_prep)
category: hands                 # hands | heads | feet | torsos | arms | forearms
index: 0                        # which mesh of the category (0..99)
mesh_path: null                 # any mesh file instead of a prepared mesh (must lie in [-0.5, 0.5]³)
fit_to_box: false               # rescale mesh_path into [-0.49, 0.49]³ instead of refusing it
points_per_step: 4000           # uniform samples of U per step for the current loss (paper: 4000)
surface_points_per_step: 4000   # samples on Σ per step for the surface loss (paper: 4000)
domain: [-1.0, 1.0]             # U = [lo, hi]³ (paper: [-1, 1]³)
boundary_weighted_fraction: 0.5 # share of U samples weighted by exp(-d_Γ²/2σ²) (paper: half; 0 = off)
boundary_sigma: 0.1             # σ of the boundary weighting (eq. 23)
surface_eps: [0.0199, 0.0201]   # ε ~ U[lo, hi] of the surface loss (eq. 24)
mesh_bounds: [-0.6, 0.6]        # marching-cubes box for evaluation (target box + margin; the comparison: eval.*)
near_surface_fraction: 0.0      # importance sampling (not the paper's): share of U samples drawn near Σ, reweighted
near_surface_radius: 0.05       #   to keep the loss unbiased (deepcurrents/data/importance.py); 0 = uniform (paper)
seed: ${seed}
num_workers: 0                  # DataLoader workers computing closest points (0: in the main process)
surface_bend_fraction: 0.0      # importance sampling of the surface loss (not the paper's): share of its points drawn
                                #   where Σ bends, reweighted (deepcurrents/data/importance.py); 0 = area sampling
