# @package _global_
# One part's shape space for a stitched body: the shared 2-core recipe (a documented departure
# from §5.3; see shape_space_fast.yaml, 3 x 128) over the same part of every prepared body in data/body (make
# prep-body), its boundary encoders reading the part's loops, which are the seams it shares with its neighbours.
# One code per body, no held-out shapes. The loop count comes from the category's manifest, so one sweep runs parts
# with 1, 2 and 5 loops (sweeps/stitch_space.yaml). Then src/edit_body.py spaces=... edits a seam and
# src/blend_bodies.py interpolates two bodies part by part, decoding each part at the new loops with no refit.
defaults:
  - shape_space_fast
  - _self_
task_name: stitch_space
model:
  frame: none                   # the recipe reads the loops' frame; the stitched bodies were measured without it
budget:
  train_seconds: 420            # 7 min of training per part (the sweep runs two parts at once on 2 cores)
data:
  root: ${paths.data_dir}/body
  category: hands_R
  num_loops: ${loops_of:${.root},${.category}}
  num_shapes: 4                 # every body of make prep-body (4 bodies)
  interpolant_points: 0         # off: the interpolant regulariser starts at step 1500 in the recipe, after this budget
  num_workers: 0                # one process per job: the sweep runs two jobs on two cores
eval:
  heldout_shapes: []
  train_shapes: all
  code_usage_pairs: [[0, 1]]
  sharpness_samples: 0          # the interpolant-sharpness measure is for shape spaces of many meshes
mesh:
  resolution: 96
