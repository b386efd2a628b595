# Random Fourier features (§4.4): sin and cos of 2π x B, B (in_dim × num_frequencies) with entries N(0, σ²).
_target_: deepcurrents.models.fourier.RandomFourierFeatures
in_dim: 3
num_frequencies: 1024     # 2 × 1024 = 2048 features
sigma: 2.0                # std of the projection entries
seed: ${seed}
