# f_θ for the plane (Figure 1): 2-D random Fourier features (2 × 256, σ = 2) → 3 × 128 softplus → 1.
defaults:
  - paper
  - _self_
encoding:
  in_dim: 2
  num_frequencies: 256
width: 128
hidden_layers: 3
