"""The neural field f_θ(x [, condition]) = h_θ([condition | γ(x)]) (Figure 2 of the paper)."""

from __future__ import annotations

import torch
from torch import nn


class NeuralField(nn.Module):
    """f_θ: an input encoding γ followed by an MLP decoder h_θ, optionally conditioned on a code.

    Args:
        encoding: module mapping (..., 3) → (..., E), e.g. `RandomFourierFeatures`.
        decoder: module mapping (..., C + E) → (..., 1), e.g. `MLP`.
        condition_dim: C, the size of the conditioning vector (0 for a single surface).
    Shapes: x (N, 3) or (B, N, 3); condition None or (B, C) → f (N,) or (B, N).
    """

    def __init__(self, encoding: nn.Module, decoder: nn.Module, condition_dim: int = 0):
        super().__init__()
        self.encoding, self.decoder, self.condition_dim = encoding, decoder, condition_dim

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor:
        h = self.encoding(x)
        if self.condition_dim:
            if condition is None or condition.shape[-1] != self.condition_dim:
                raise ValueError(f"this field needs a condition of size {self.condition_dim}")
            cond = condition[:, None, :].expand(*h.shape[:-1], self.condition_dim)
            h = torch.cat([cond, h], dim=-1)
        return self.decoder(h).squeeze(-1)


def build_field(encoding: nn.Module, width: int, hidden_layers: int, activation: str,
                condition_dim: int = 0) -> NeuralField:
    """The paper's f_θ from an encoding and decoder sizes (the decoder's input size is derived)."""
    from deepcurrents.models.mlp import MLP

    decoder = MLP(encoding.out_dim + condition_dim, width, hidden_layers, 1, activation)
    return NeuralField(encoding, decoder, condition_dim)
