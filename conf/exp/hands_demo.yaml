# @package _global_
# `make demo`: the hands on the shared 2-core recipe (shape_space_fast.yaml, 3 x 128) cut to 17 minutes of training,
# then an evaluation sized to match (every training hand, one held-out hand, one code-usage pair). 3 x 128, not
# hands_fast's 4 x 128: at so short a budget the shallower network fits a held-out hand better.
defaults:
  - shape_space_fast
  - _self_
task_name: shape_space_hands_demo
budget:
  train_seconds: 1020          # 17 min of training, so that the whole `make demo` stays a short job
eval:
  heldout_shapes: [8]
  fit_steps: 100
  code_usage_pairs: [[0, 3]]
