# @package _global_
# A faster-converging minimal surface on CPUs (issue 13): a documented departure from §5.1, not the paper.
# The paper's network and loss, with bf16 decoder products where the machine has fast bf16 (precision=auto:
# AMX CPUs, bf16 GPUs; fp32 elsewhere) and a warm-up + cosine schedule over max_steps. Any boundary:
#   python src/train.py exp=minimal_fast boundary=coaxial_circles
# Curves it was chosen from: docs/results.md § Time to quality.
defaults:
  - override /scheduler: cosine
  - _self_
scheduler:
  total_seconds: ${budget.train_seconds}  # with a time budget the decay ends at it (or at max_steps, if sooner)
task_name: minimal_fast
model:
  precision: auto
optimizer:
  lr: 1.0e-3
  fused: true               # one fused Adam kernel (torch >= 2.4; same update): 5x faster over the grid's rows
trainer:
  max_steps: 1500
