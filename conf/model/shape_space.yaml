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
