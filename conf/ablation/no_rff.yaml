# @package _global_
# §5.4: no random Fourier features (x goes straight into the MLP).
defaults:
  - override /model/encoding: identity
