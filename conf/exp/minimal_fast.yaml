# @package _global_
# A faster-converging minimal surface on CPUs: a documented departure from §5.1 (docs/results.md § Time to quality).
# The paper's loss with a multiresolution grid (8 levels up to 128) and a 2 × 64 MLP instead of the RFF network,
# bf16 decoder products where the machine has fast bf16 (precision=auto) and a warm-up + cosine schedule over
# max_steps or budget.train_seconds. model=paper: the paper's network; model=grid: the reconstructions' finer grid.
#   python src/train.py exp=minimal_fast boundary=coaxial_circles
defaults:
  - override /model: grid_coarse   # the grid with 8 levels up to 128 (model=grid: 12 up to 512)
  - override /scheduler: cosine
  - _self_
scheduler:
  total_seconds: ${budget.train_seconds}  # with a time budget the decay ends at it (or at max_steps, if sooner)
task_name: minimal_fast
model:
  precision: auto
optimizer:
  lr: 1.0e-3
  fused: true               # one fused Adam kernel (torch >= 2.4; same update): much faster over the grid's rows
trainer:
  max_steps: 3000           # a time budget ends the cosine sooner
