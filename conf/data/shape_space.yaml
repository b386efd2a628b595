# Shape spaces (§5.3): batches of augmented training meshes of one prepared category, fresh samples every step.
_target_: deepcurrents.data.shape_space.ShapeSpaceData
root: ${paths.data_dir}/prepared  # prepared categories (python -m data_prep)
category: hands                 # hands | heads | feet | torsos | arms | forearms
num_shapes: 96                  # training meshes 0..num_shapes-1 (one code each); the rest are held out
num_loops: ${loops_of:${.root},${.category}}  # boundary loops per mesh: the prepared category's (torsos: 5)
shapes_per_batch: 8             # meshes per step (paper: 8)
points_per_shape: 4000          # uniform samples of U per mesh for the current loss (paper: 4000)
surface_points_per_shape: 4000  # samples on each augmented Σ for the surface loss
domain: [-1.0, 1.0]             # U = [lo, hi]³
boundary_weighted_fraction: 0.5 # share of U samples weighted by exp(-d_Γ²/2σ²) (eq. 23)
boundary_sigma: 0.1             # σ of eq. 23
surface_eps: [0.0199, 0.0201]   # ε ~ U[lo, hi] of the surface loss (eq. 24)
augment: true                   # the §5.3 augmentation (false: the meshes as prepared)
rotation_deg: 10.0              # Euler angles ~ U[-r, r]° each
loop_scale: [0.85, 1.15]        # each loop rescaled by U[lo, hi] along each of its two principal directions
shift: 0.05                     # offset ~ U[-s, s]³
max_extent: 0.6                 # keep the augmented mesh inside |x|∞ <= this (clamps the shift)
mesh_bounds: [-0.6, 0.6]        # marching-cubes box for evaluation (the evaluation itself: eval.*)
seed: ${seed}
num_workers: 0                  # DataLoader workers running the augmentation (0: in the main process)
near_surface_fraction: 0.0      # share of the current-loss points drawn near each augmented mesh (0: the paper's uniform)
near_surface_radius: 0.05       # the band those points are drawn from
interpolant_points: 0           # P > 0: per mesh, a random code/loop mixture and P points for its Euclidean mass (0: off)
interpolant_start_step: 0       # the first step with interpolants (let the data terms form the sheets first)
