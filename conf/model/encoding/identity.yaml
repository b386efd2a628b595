# No encoding: x enters the MLP directly (the "no random Fourier features" ablation, §5.4).
_target_: deepcurrents.models.fourier.IdentityEncoding
in_dim: 3
# The RFF's keys, unused here: present so that the overrides of an experiment or sweep that sizes the RFF
# (e.g. model.encoding.num_frequencies=256) still apply when the ablation swaps the encoding.
num_frequencies: null
sigma: null
seed: null
