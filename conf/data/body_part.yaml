# One part of one prepared body, for stitching: mesh `body` of a category of data/body (make prep-body),
# e.g. data.category=hands_L data.body=0; every setting: src/deepcurrents/config/data.py (BodyPartData).
defaults:
  - /data_settings/body_part@_here_
  - _self_
_target_: deepcurrents.data.reconstruction.BodyPartData
root: ${paths.data_dir}/body    # python -m data_prep --config-name body
index: ${.body}
seed: ${seed}
