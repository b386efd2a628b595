# @package _global_
# `make demo`: the hands on the shared 2-core recipe (shape_space_fast.yaml, 3 x 128) cut to a ~25-minute job on
# 2 CPU cores including set-up (issue 14): 17 minutes of training, then an evaluation sized to match (every training
# hand, one held-out hand, one code-usage pair). 3 x 128, not hands_fast's 4 x 128: at 13 min 4 x 128 fit held-out
# hand 8 to 0.022 (3 x 128: 0.012).
defaults:
  - shape_space_fast
  - _self_
task_name: shape_space_hands_demo
budget:
  train_seconds: 1020          # measured alone: make demo 22 min 18 s, training hands 0.0134 (13 min: 0.0150-0.0187)
data:
  heldout_shapes: [8]
  fit_steps: 100
  code_usage_pairs: [[0, 3]]
