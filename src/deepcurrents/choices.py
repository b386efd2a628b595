"""The names a config chooses among, apart from the modules that implement them: checking a config imports no torch.

Each implementing module reads its names from here (the activation table zips them with its classes, strictly), so
a name is written once.
"""

# model.activation: the decoder's nonlinearity (`deepcurrents.models.mlp`).
ACTIVATIONS = ("softplus", "relu", "silu", "tanh")
# model.frame: none, the paper's world coordinates; loops, the loops' rigid frame (`deepcurrents.models.loop_frame`).
FRAMES = ("none", "loops")
# data.fit_init: where a held-out fit starts (`deepcurrents.code_fitting`).
FIT_INITS = ("mean", "best_training")
