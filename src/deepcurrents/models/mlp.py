"""The MLP decoder h_θ of DeepCurrents (§4.4)."""

from __future__ import annotations

from torch import nn

from deepcurrents.choices import ACTIVATIONS as ACTIVATION_NAMES
from deepcurrents.errors import ConfigError

ACTIVATIONS = dict(zip(ACTIVATION_NAMES, (nn.Softplus, nn.ReLU, nn.SiLU, nn.Tanh), strict=True))

# Paper network: 2048 → 256 → 256 → 256 → 256 → 1 with softplus; with the 3×1024 RFF matrix that is the
# 725,249 weights quoted in §5.1.
PAPER_WIDTH = 256
PAPER_HIDDEN_LAYERS = 4


def make_activation(name: str) -> nn.Module:
    if name not in ACTIVATIONS:
        raise ConfigError(f"model.activation={name!r}: unknown activation; known: {', '.join(ACTIVATIONS)}")
    return ACTIVATIONS[name]()


class MLP(nn.Module):
    """A plain MLP: `hidden_layers` Linear+activation blocks of size `width`, then a Linear to `out_dim`.

    Shapes: (..., in_dim) → (..., out_dim).
    """

    def __init__(self, in_dim: int, width: int = PAPER_WIDTH, hidden_layers: int = PAPER_HIDDEN_LAYERS,
                 out_dim: int = 1, activation: str = "softplus"):
        super().__init__()
        if hidden_layers < 1 or width < 1:
            raise ValueError(f"MLP needs hidden_layers >= 1 and width >= 1, got {hidden_layers}, {width}")
        layers: list[nn.Module] = []
        d = in_dim
        for _ in range(hidden_layers):
            layers += [nn.Linear(d, width), make_activation(activation)]
            d = width
        layers.append(nn.Linear(d, out_dim))
        self.net = nn.Sequential(*layers)
        self.activation = activation

    def forward(self, x, first_bias=None):
        """(..., in_dim) → (..., out_dim); first_bias (..., W) or None is added to the first layer's output."""
        if first_bias is None:
            return self.net(x)
        return self.net[1:](self.net[0](x) + first_bias)

    @property
    def linears(self) -> list[nn.Linear]:
        return [m for m in self.net if isinstance(m, nn.Linear)]
