# A stitched reconstruction of one body: each of its 14 parts reconstructed with its own current
# (exp stitch_part: recon_hand_fast for a 150 s budget per part), one job per part, then joined by src/assemble.py:
#   make prep-body
#   python src/train.py -m --config-dir sweeps --config-name stitch_body data.body=0
#   python src/assemble.py runs=multirun/stitch_body/body0
# The jobs run one after another (Hydra's basic launcher); to use both cores, two sweeps over half the parts each
# with num_threads=1 (data.category=heads,torsos,... on the command line overrides the list; the subdir per part keeps
# them in one folder). Longer parts: budget.train_seconds=1200; every seam within the grid: stitch_body_seams.yaml.
defaults:
  - train
  - override /exp: stitch_part
  - _self_
task_name: stitch_body
hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/stitch_body/body${data.body}
    subdir: ${data.category}    # one folder per part: src/assemble.py reads <dir>/<part>/surface/mesh.ply
  sweeper:
    params:
      data.category: heads,torsos,arms_R,arms_L,forearms_R,forearms_L,hands_R,hands_L,thighs_R,thighs_L,shins_R,shins_L,feet_R,feet_L
