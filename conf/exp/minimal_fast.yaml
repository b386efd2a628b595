# @package _global_
# A faster-converging minimal surface on CPUs (issue 13): a documented departure from §5.1, not the paper.
# The paper's loss with f_θ a multiresolution feature grid of 8 levels up to 128 cells and a 2 × 64 MLP
# (model=grid_coarse) instead of the paper's RFF network, bf16 decoder products where the machine has fast bf16
# (precision=auto: AMX CPUs, bf16 GPUs; fp32 elsewhere) and a warm-up + cosine schedule over max_steps (or
# budget.train_seconds). Any boundary:
#   python src/train.py exp=minimal_fast boundary=coaxial_circles
# The paper's network with this schedule: model=paper; the finer grid of the reconstructions: model=grid. Curves
# it was chosen from: docs/results.md § Time to quality (AMD EPYC, fp32, 3 min on the disk: mesh area +0.11 %
# with the grid against +14.5 % with the paper's network, which makes 4.6x fewer steps there; 8 coarse levels
# instead of 12: mean distance 0.0024 / 0.0025 on two seeds; 5 min on the trefoil and the Hopf link: the least
# mass of the three networks, no loose pieces).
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
  fused: true               # one fused Adam kernel (torch >= 2.4; same update): 5x faster over the grid's rows
trainer:
  max_steps: 3000           # ~5 min at one thread on an EPYC (9.4 steps/s); a time budget ends the cosine sooner
