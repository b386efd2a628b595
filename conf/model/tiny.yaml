# A small f_θ for tests and quick CPU checks.
defaults:
  - paper
  - _self_
encoding:
  num_frequencies: 64
width: 64
hidden_layers: 2
