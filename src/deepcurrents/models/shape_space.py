"""The boundary-conditioned auto-decoder of shape spaces (§4.4, §5.3): f_θ(x | z_j, z_Γ1 … z_ΓB).

    condition = [z_j | E₁(Γ₁) | … | E_B(Γ_B)],   f(x) = h_θ([condition | RFF(x)])

z_j is a trainable identity code per training mesh (an `nn.Embedding`, initialised N(0, 0.1²)); E_i is the
boundary encoder of loop i (`BoundaryEncoder`, one per loop: loop i is the same anatomical boundary in every
mesh of a category). The decoder is a plain `NeuralField` with condition_dim = C, so the explicit-gradient
training path (`deepcurrents.fast_current`) applies with the condition entering as a per-shape bias.

Batch keys read by `encode_condition`: ``shape_index`` (Bt,) long, ``loops`` a list of B tensors (Bt, b_i, 3)
(the sample's augmented loops), and optionally ``codes`` (Bt, latent_dim) to use instead of the embedding
(interpolated codes, or a code being fitted to an unseen shape).
"""

from __future__ import annotations

import torch
from torch import nn

from deepcurrents.models.boundary_encoder import (
    PAPER_BOUNDARY_CHANNELS,
    PAPER_BOUNDARY_KERNELS,
    BoundaryEncoder,
)
from deepcurrents.models.field import build_field

# §4.4 / §5.3: identity codes of size 256 drawn from N(0, 0.1²).
PAPER_LATENT_DIM = 256
PAPER_CODE_STD = 0.1


class ShapeSpaceField(nn.Module):
    """Identity codes + per-loop boundary encoders + a conditioned `NeuralField`.

    Args:
        encoding, width, hidden_layers, activation, grad, precision, compile: the decoder, as `build_field`.
        num_shapes: training meshes (one code each).
        num_loops: boundary loops per mesh (one encoder each).
        latent_dim: size of an identity code (paper: 256).
        boundary_channels: size of a boundary code (paper: 256); boundary_kernels: the encoder's kernels.
        code_std: std of the codes' initialisation (paper: 0.1).
        code_lr_scale: the codes' learning rate as a multiple of the optimiser's (paper: 1).
    Shapes: forward x (Bt, N, 3), condition (Bt, C) → (Bt, N); C = latent_dim + num_loops·boundary_channels.
    """

    def __init__(self, encoding: nn.Module, width: int, hidden_layers: int, activation: str, num_shapes: int,
                 num_loops: int, latent_dim: int = PAPER_LATENT_DIM, boundary_channels: int = PAPER_BOUNDARY_CHANNELS,
                 boundary_kernels=PAPER_BOUNDARY_KERNELS, code_std: float = PAPER_CODE_STD, grad: str = "explicit",
                 precision: str = "fp32", compile: bool = False, code_lr_scale: float = 1.0):
        super().__init__()
        if num_shapes < 1 or num_loops < 1:
            raise ValueError(f"a shape space needs num_shapes >= 1 and num_loops >= 1, got {num_shapes}, {num_loops}")
        self.num_shapes, self.num_loops, self.latent_dim = int(num_shapes), int(num_loops), int(latent_dim)
        self.codes = nn.Embedding(self.num_shapes, self.latent_dim)
        nn.init.normal_(self.codes.weight, 0.0, code_std)
        if code_lr_scale != 1.0:  # the optimiser gives the codes lr × this (`CurrentModule.parameter_groups`)
            self.codes.weight._lr_scale = float(code_lr_scale)
        self.boundary_encoders = nn.ModuleList(BoundaryEncoder(boundary_channels, boundary_kernels)
                                               for _ in range(self.num_loops))
        self.condition_dim = self.latent_dim + self.num_loops * boundary_channels
        self.net = build_field(encoding, width, hidden_layers, activation, self.condition_dim, grad, precision,
                               compile)

    def condition(self, codes: torch.Tensor, loops: list[torch.Tensor]) -> torch.Tensor:
        """[z | E₁(Γ₁) | … | E_B(Γ_B)] from codes (Bt, latent_dim) and loops [(Bt, b_i, 3)] → (Bt, C)."""
        if len(loops) != self.num_loops:
            raise ValueError(f"this shape space has {self.num_loops} boundary loops per shape, got {len(loops)}")
        dtype = codes.dtype
        return torch.cat([codes, *(enc(lp.to(dtype)) for enc, lp in zip(self.boundary_encoders, loops))], dim=-1)

    def encode_condition(self, batch: dict) -> torch.Tensor:
        """The condition of a batch (the hook of `deepcurrents.objectives.condition_of`)."""
        codes = batch.get("codes")
        if codes is None:
            codes = self.codes(batch["shape_index"])
        return self.condition(codes, list(batch["loops"]))

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor:
        return self.net(x, condition)

    @property
    def has_explicit_grad(self) -> bool:
        return self.net.has_explicit_grad

    def value_and_input_grad(self, x, condition=None, create_graph: bool = True):
        return self.net.value_and_input_grad(x, condition, create_graph)


class FixedCondition(nn.Module):
    """One shape of a conditioned field seen as a single-surface field: x (N, 3) → f(x | c) (N,).

    Lets the single-surface tools (meshing, the reconstruction metrics) run on one cell of a shape space.
    condition: (1, C).
    """

    condition_dim = 0  # a single-surface field: it takes no condition of its own

    def __init__(self, field: nn.Module, condition: torch.Tensor):
        super().__init__()
        self.field = field
        self.c = condition.detach()

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor:
        return self.field(x[None], self.c.to(x))[0]

    @property
    def has_explicit_grad(self) -> bool:
        return bool(getattr(self.field, "has_explicit_grad", False))

    def value_and_input_grad(self, x, condition=None, create_graph: bool = True):
        f, g = self.field.value_and_input_grad(x[None], self.c.to(x), create_graph)
        return f[0], g[0]
