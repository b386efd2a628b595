# The boundary-conditioned auto-decoder (§4.4, Figure 2 bottom): [z | z_Γ1 … z_ΓB | RFF(x)] → the paper's MLP.
defaults:
  - paper                   # RFF (2048 features, σ = 2) + 4 × 256 softplus decoder, explicit ∇f
  - _self_
_target_: deepcurrents.models.shape_space.ShapeSpaceField
num_shapes: ${data.num_shapes}   # one identity code per training mesh
num_loops: ${data.num_loops}     # one boundary encoder per loop
latent_dim: 256             # size of an identity code z_j (paper: 256)
boundary_channels: 256      # channels of every boundary-encoder layer = size of z_Γi (paper: 256)
boundary_kernels: [5, 3, 3] # circular Conv1d kernels, stride 1 (paper: 5, 3, 3)
code_std: 0.1               # codes initialised N(0, code_std²) (paper: 0.1)
code_lr_scale: 1.0          # the codes' learning rate as a multiple of optimizer.lr (paper: 1)
frame: none                 # none (paper): x as given; loops: x in the rigid frame aligning the shape's loops to the mean loops
# Local codes (a departure from the paper, after Deep Local Shapes): per shape a lattice of latent vectors beside z
local_resolution: 0         # cells per axis of each shape's lattice; 0 (paper): no local codes
local_features: 16          # numbers per lattice vertex
local_std: 0.0              # their initialisation's std: 0 starts every shape as its global code alone
local_dropout: 0.0          # share of lattice vertices dropped in training (so the decoder keeps using z)
local_bounds: ${data.mesh_bounds}  # the lattice's box, in the loops' frame with frame=loops
