# No encoding: x enters the MLP directly (the "no random Fourier features" ablation, §5.4).
_target_: deepcurrents.models.fourier.IdentityEncoding
in_dim: 3
