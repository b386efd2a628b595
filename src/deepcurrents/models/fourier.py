"""Random Fourier features (Tancik et al. 2020), as DeepCurrents uses them (§4.4)."""

from __future__ import annotations

import math

import torch
from torch import nn

from deepcurrents.fast_current import decoder_layers, rff_mlp_value, rff_mlp_value_and_grad

# Paper: 2048 features = sin and cos of 1024 projections, entries N(0, σ²) with σ = 2.
PAPER_NUM_FREQUENCIES = 1024
PAPER_SIGMA = 2.0


class RandomFourierFeatures(nn.Module):
    """γ(x) = [sin(2π xB), cos(2π xB)] with a fixed random B ∈ R^{d×m}, B_ij ~ N(0, σ²).

    Args:
        in_dim: d, the dimension of x (3 for surfaces, 2 for the planar case).
        num_frequencies: m; the output has 2m features.
        sigma: standard deviation of B's entries (bandwidth of the encoding).
        seed: B is drawn from its own generator so that it does not depend on the global RNG state.
    Shapes: x (..., d) → (..., 2m).
    """

    def __init__(self, in_dim: int = 3, num_frequencies: int = PAPER_NUM_FREQUENCIES,
                 sigma: float = PAPER_SIGMA, seed: int = 0):
        super().__init__()
        g = torch.Generator().manual_seed(seed)
        self.register_buffer("B", torch.randn(in_dim, num_frequencies, generator=g) * sigma)
        self.in_dim, self.out_dim = in_dim, 2 * num_frequencies

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p = (2 * math.pi) * (x @ self.B)
        return torch.cat([torch.sin(p), torch.cos(p)], dim=-1)

    # An explicit encoding (`deepcurrents.models.base.ExplicitEncoding`): f and ∇f of MLP([c | γ(x)]) written out.

    def mlp_value(self, field, x: torch.Tensor, condition: torch.Tensor | None = None,
                  mm_dtype: torch.dtype | None = None, local=None) -> torch.Tensor:
        return rff_mlp_value(x, self.B, *decoder_layers(field), field.decoder.activation, condition, mm_dtype,
                             local)

    def mlp_value_and_grad(self, field, x: torch.Tensor, condition: torch.Tensor | None = None,
                           mm_dtype: torch.dtype | None = None, local=None) -> tuple[torch.Tensor, torch.Tensor]:
        return rff_mlp_value_and_grad(x, self.B, *decoder_layers(field), field.decoder.activation, condition,
                                      mm_dtype, local)


class IdentityEncoding(nn.Module):
    """No encoding (the "no random Fourier features" ablation, §5.4). Shapes: x (..., d) → (..., d).

    The RFF's settings (num_frequencies, sigma, seed) are accepted and unused, so that the ablation
    (`ablation=no_rff`, which swaps the encoding group) applies on top of experiments that size the RFF.
    """

    def __init__(self, in_dim: int = 3, num_frequencies: int | None = None, sigma: float | None = None,
                 seed: int | None = None):
        super().__init__()
        self.in_dim = self.out_dim = in_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x
