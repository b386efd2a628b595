# f_θ as in §4.4: 2048 random Fourier features (3×1024, σ = 2) → 4 × 256 softplus → 1 (725,249 weights).
defaults:
  - encoding: rff           # rff | identity (model/encoding=identity: the no-RFF ablation)
  - _self_
_target_: deepcurrents.models.field.build_field
width: 256                  # hidden units per layer
hidden_layers: 4            # Linear+activation blocks before the output layer
activation: softplus        # softplus | relu | silu | tanh
grad: explicit              # ∇f while training: explicit (no double backward, fast_current.py) | autograd (reference)
precision: fp32             # matmuls of the explicit path while training: fp32 | bf16 | auto (bf16 on AMX CPUs / bf16 GPUs)
compile: false              # torch.compile the explicit path's elementwise kernels (first step slower)
