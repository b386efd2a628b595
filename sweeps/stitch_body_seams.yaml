# A stitched body whose every seam ends within its parts' grid spacing (data/body cut with seam_cut=mitre, what
# `make prep-body` makes): stitch_body with a step count per part instead of 150 s each. The torso, arms, forearms
# and shins get 2000 steps (with 600 their rims at the shoulders, hips and elbows stop short of the loop), the rest
# 600. One thread per job, two sweeps side by side on 2 cores:
#   python src/train.py -m --config-dir sweeps --config-name stitch_body_seams data.body=0 data.category=arms_R,forearms_R,torsos,shins_R,heads,hands_R,thighs_R &
#   python src/train.py -m --config-dir sweeps --config-name stitch_body_seams data.body=0 data.category=arms_L,forearms_L,shins_L,hands_L,thighs_L,feet_R,feet_L
#   python src/assemble.py runs=multirun/stitch_body_seams/body0
defaults:
  - train
  - override /exp: stitch_part
  - _self_
task_name: stitch_body_seams
num_threads: 1
# Steps per part (600 for a part not named); the cosine decay ends at the step count.
vars:
  part_steps: {torsos: 2000, arms_R: 2000, arms_L: 2000, forearms_R: 2000, forearms_L: 2000, shins_R: 2000, shins_L: 2000}
trainer:
  max_steps: ${oc.select:vars.part_steps.${data.category},600}
budget:
  train_seconds: 100000       # steps, not seconds, end each part's training
hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/stitch_body_seams/body${data.body}
    subdir: ${data.category}
  sweeper:
    params:
      data.category: heads,torsos,arms_R,arms_L,forearms_R,forearms_L,hands_R,hands_L,thighs_R,thighs_L,shins_R,shins_L,feet_R,feet_L
