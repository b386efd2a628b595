# @package _global_
# §5.4: the current loss only (no surface hinge loss).
objective:
  surface_loss: false
