# f_θ = a small MLP over a multiresolution feature grid (not the paper's network).
defaults:
  - paper
  - override encoding: grid
  - _self_
width: 64
hidden_layers: 2
activation: softplus
