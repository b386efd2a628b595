# The paper's MLP without random Fourier features: x enters the MLP directly (the §5.4 ablation).
defaults:
  - paper
  - override encoding: identity
  - _self_
