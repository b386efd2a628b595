# A multiresolution feature grid (dense coarse levels, hashed fine ones) with a closed-form Jacobian, so that
# ∇f needs no double backward (deepcurrents/models/grid.py). Not the paper's encoding: a faster-converging
# alternative measured in docs/results.md § Time to quality.
_target_: deepcurrents.models.grid.MultiResolutionGrid
in_dim: 3
levels: 12                  # L resolutions from base_resolution to max_resolution (geometric)
features_per_level: 2       # F learned values per vertex and level
base_resolution: 16         # cells per axis of the coarsest level
max_resolution: 512         # cells per axis of the finest level (over bounds: 2/512 ≈ 0.004)
log2_table_size: 17         # rows per level; a level with more vertices is hashed (instant-NGP: 19; 17 keeps
                            # the optimiser step over all rows cheap on a CPU)
bounds: ${data.domain}      # the grid covers U
interpolation: linear       # linear | smoothstep
include_input: true         # x itself beside the features
lr_scale: 10.0              # the features' lr = optimizer.lr × this
coarse_to_fine_steps: 0     # K > 0: levels switched on one by one over the first K steps (0: all on throughout)
seed: ${seed}
