# @package _global_
# §5.4: w_x = 1 for every sample (no Gaussian weighting near Γ).
data:
  boundary_weighted_fraction: 0.0
