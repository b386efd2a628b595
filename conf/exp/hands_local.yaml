# @package _global_
# A hand shape space that composes parts: hands_fast with local codes beside the global code (a departure from
# §5.3, after Deep Local Shapes). Each hand's code is [z | G]: z carries the identity, G a 6³-cell lattice of
# 8-number codes over the box in the loops' frame (a cell ≈ 0.2, two fingers wide) read by trilinear
# interpolation; a quarter of G's vertices are dropped in training so the decoder keeps using z. A held-out fit
# moves z alone for its first half, then both (one start: 3 starts in the same fit budget fitted less close).
# Then: python src/interpolate.py ckpt=<run>/checkpoints/last.ckpt
defaults:
  - hands_fast
  - _self_
task_name: shape_space_hands_local
model:
  local_resolution: 6
  local_features: 8
  local_dropout: 0.25
