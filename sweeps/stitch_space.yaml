# A stitched shape space: one shape space per part of the prepared bodies (exp stitch_space:
# hands_fast over the 4 bodies of make prep-body, 420 s of training per part), its encoders reading the part's
# loops, which are the seams. Then decode bodies from it with no refit:
#   make prep-body
#   python src/train.py -m --config-dir sweeps --config-name stitch_space
#   python src/edit_body.py spaces=multirun/stitch_space seam=forearms_R-hands_R scale=1.25
#   python src/blend_bodies.py spaces=multirun/stitch_space a=0 b=1
# The jobs run one after another (Hydra's basic launcher), one thread each; to use both cores run two sweeps over
# half the parts each (data.category=heads,torsos,... on the command line; the subdir per part keeps them in one
# folder). Longer parts: budget.train_seconds=1200.
defaults:
  - train
  - override /exp: stitch_space
  - _self_
task_name: stitch_space
hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/stitch_space
    subdir: ${data.category}    # one folder per part: src/edit_body.py and src/blend_bodies.py read <dir>/<part>
  sweeper:
    params:
      data.category: heads,torsos,arms_R,arms_L,forearms_R,forearms_L,hands_R,hands_L,thighs_R,thighs_L,shins_R,shins_L,feet_R,feet_L
