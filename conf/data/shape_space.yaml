# Shape spaces (§5.3): batches of augmented training meshes of one prepared category, fresh samples every step.
# Every setting, its default, its bound and what it does: src/deepcurrents/config/data.py (ShapeSpaceData);
# here only what comes from the run.
defaults:
  - /data_settings/shape_space@_here_
  - _self_
_target_: deepcurrents.data.shape_space.ShapeSpaceData
root: ${paths.data_dir}/prepared  # prepared categories (python -m data_prep)
num_loops: ${loops_of:${.root},${.category}}  # boundary loops per mesh: the prepared category's (torsos: 5)
seed: ${seed}
