# @package _global_
# The shape-space fast presets without the interpolant regulariser (no interpolants drawn, no term).
data:
  interpolant_points: 0
