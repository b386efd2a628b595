# @package _global_
# One part of a stitched body: recon_hand_fast (a documented departure from §5.2: see that file) on a
# part of data/body, trained for a time budget rather than the full 15k steps, so that the 14 parts of a body fit
# one CPU session; sweeps/stitch_body.yaml runs every part. More time: budget.train_seconds=1200.
defaults:
  - recon_hand_fast
  - override /data: body_part
  - override /model: paper      # the RFF network the parts were measured with (the preset's grid is not checked here)
  - _self_
task_name: stitch_part
data:
  category: torsos
  index: ${data.body}           # recon_hand_fast sets index 0; a body part is named by data.body
  surface_eps: [0.0199, 0.0201] # the paper's ε: parts are welded along Γ, so their level sets must pass through it
mesh:
  level: boundary               # s = mean f over Γ (the paper's rule), as the seams need
  resolution: 128               # the paper's ε leaves a jump wider than a 128³ cell: no need for recon_hand_fast's 256³
  adaptive: false
  prune_relative: 0.0           # the paper's δ alone, as the parts were measured
budget:
  train_seconds: 150            # 2.5 min of training per part, so that a body's 14 parts fit one CPU session
