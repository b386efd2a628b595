# One part of one prepared body, for stitching: mesh `body` of a category of data/body (make prep-body),
# e.g. data.category=hands_L data.body=0; everything else as conf/data/reconstruction.yaml.
defaults:
  - reconstruction
  - _self_
_target_: deepcurrents.data.reconstruction.BodyPartData
root: ${paths.data_dir}/body    # python -m data_prep --config-name body
category: torsos                # heads | torsos | <arms|forearms|hands|thighs|shins|feet>_<R|L>
body: 0                         # which body (mesh index; every part of a body is cut from the same mesh)
index: ${.body}
