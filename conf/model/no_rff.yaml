# The paper's MLP without random Fourier features: x enters the MLP directly (the §5.4 ablation).
_target_: deepcurrents.models.field.build_field
encoding:
  _target_: deepcurrents.models.fourier.IdentityEncoding
  in_dim: 3
width: 256                  # hidden units per layer
hidden_layers: 4            # Linear+activation blocks before the output layer
activation: softplus        # softplus | relu | silu | tanh
