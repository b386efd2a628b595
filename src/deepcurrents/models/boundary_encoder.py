"""The boundary encoder E^Γ of the shape-space auto-decoder (§4.4, Figure 2 bottom): one loop → one code z_Γ."""

from __future__ import annotations

import torch
from torch import nn

# §4.4: three 1-D circular convolutions, kernels 5, 3, 3, stride 1, 256 channels, ReLU between them.
PAPER_BOUNDARY_KERNELS = (5, 3, 3)
PAPER_BOUNDARY_CHANNELS = 256


class BoundaryEncoder(nn.Module):
    """z_Γ = mean over the loop's vertices of conv₃(relu(conv₂(relu(conv₁(v))))) with circular padding.

    Circular convolutions commute with cyclic shifts of the vertices and the mean forgets the position, so
    z_Γ does not depend on which vertex the loop starts at (a loop has no first vertex).

    Args:
        channels: output channels of every layer (the code size).
        kernels: kernel size of each layer (odd, so that padding k // 2 keeps the length).
        in_dim: coordinates per vertex.
    Shapes: loop (Bt, b, 3) → (Bt, channels).
    """

    def __init__(self, channels: int = PAPER_BOUNDARY_CHANNELS, kernels=PAPER_BOUNDARY_KERNELS, in_dim: int = 3):
        super().__init__()
        if any(k % 2 == 0 for k in kernels):
            raise ValueError(f"boundary encoder kernels must be odd, got {list(kernels)}")
        layers, d = [], in_dim
        for k in kernels:
            layers.append(nn.Conv1d(d, channels, int(k), stride=1, padding=int(k) // 2, padding_mode="circular"))
            d = channels
        self.convs = nn.ModuleList(layers)
        self.out_dim = channels

    def forward(self, loop: torch.Tensor) -> torch.Tensor:
        h = loop.transpose(-1, -2)  # (Bt, 3, b)
        for i, conv in enumerate(self.convs):
            h = conv(h)
            if i < len(self.convs) - 1:
                h = torch.relu(h)
        return h.mean(dim=-1)
