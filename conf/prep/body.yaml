# Whole bodies for stitching: every part of the same Anny bodies, both sides, with a seam table per
# body. `python -m data_prep --config-name body` (what `make prep-body` runs) -> data/body/<part>/, data/body/seams/.
defaults:
  - prep
  - _self_

out_dir: data/body
seam_tables: true           # data/body/seams/<mesh>.json: which loop of which part is which loop of which other
source:
  categories: [heads, torsos, arms, forearms, hands, thighs, shins, feet]
  side: both                # hands_R and hands_L, ...: 14 parts per body
  seam_cut: mitre           # shoulders, hips across the limb's bone, elbows at their mitre, knees along their plane
  n_meshes: 4               # bodies (a stitched reconstruction fits one; a few to interpolate between)
