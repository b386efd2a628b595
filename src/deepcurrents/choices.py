"""The names a config chooses among, apart from the modules that implement them: checking a config imports no torch.

Each implementing module reads its names from here (the activation table zips them with its classes, strictly), so
a name is written once.
"""

# model.activation: the decoder's nonlinearity (`deepcurrents.models.mlp`).
ACTIVATIONS = ("softplus", "relu", "silu", "tanh")
# model.frame: none, the paper's world coordinates; loops, the loops' rigid frame (`deepcurrents.models.loop_frame`).
FRAMES = ("none", "loops")
# eval.fit_init: where a held-out fit starts (`deepcurrents.code_fitting`).
FIT_INITS = ("mean", "best_training")
# model.precision: the training matmuls' dtype (`deepcurrents.models.field.resolve_precision`).
PRECISIONS = ("fp32", "bf16", "auto")
# matmul_precision: torch.set_float32_matmul_precision (high: TF32 on GPUs).
MATMUL_PRECISIONS = ("highest", "high", "medium")
# model.grad: how ∇_x f is computed while training (`deepcurrents.models.field`): explicit, the chain rule written
# out (a first-order backward); autograd, a double backward (the reference).
GRAD_MODES = ("explicit", "autograd")
