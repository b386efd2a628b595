"""A shape space as one template deformed per shape (after DIF-Net, Deng et al. 2021, and Neural Parametric Models,
Palafox et al. 2021): a departure from the paper's auto-decoder, selected by `model=shape_space_template`.

    f(x | c) = T(y + D(y | c)) + e(y | c),    y: x in the loops' frame,   c = [z | E₁(Γ₁) | … | E_B(Γ_B)]

T is one unconditioned field shared by every shape (the template, `NeuralField` over the run's encoding); D (a
displacement, 3 numbers) and e (a small correction of f) are one conditioned network: a Fourier-feature MLP of
its own whose last layer starts at zero, so every shape starts as the template exactly. The loops serve as
correspondences: `loop_correspondence` is the mean squared distance from each shape's loop vertices carried by D
to the category's mean loops (the frame template), the template's own boundary; the shape-space objective adds
it (weighed by ``loss_weights.loop_correspondence``). Interpolating codes then morphs one template.

∇f has no closed form here (it passes through D's Jacobian): the current takes autograd's ∇f.
Shapes: forward x (Bt, N, 3), condition (Bt, C) → (Bt, N).
"""

from __future__ import annotations

import torch
from torch import nn

from deepcurrents.errors import ConfigError
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.models.mlp import MLP
from deepcurrents.models.shape_space import ShapeSpaceField

# Outputs of the deformation network: the displacement D (3) and the correction e (1).
DEFORMATION_OUTPUTS = 4
# The deformation's own Fourier features: smooth (σ = 1) beside the template's, which carry the detail.
DEFAULT_DEFORMATION_SIGMA = 1.0
# Its RFF seed, apart from the template encoding's (seed 0), so that the two bases differ.
DEFORMATION_SEED = 1


class TemplateShapeSpaceField(ShapeSpaceField):
    """`ShapeSpaceField`'s codes, boundary encoders and frame, with the decoder f = T(y + D) + e.

    Args (beyond `ShapeSpaceField`'s, which needs frame="loops" and no local codes here):
        deformation_frequencies, deformation_sigma: the deformation network's RFF (m, σ).
        deformation_width, deformation_layers: its MLP.
    """

    def __init__(self, *args, deformation_frequencies: int = 64, deformation_sigma: float = DEFAULT_DEFORMATION_SIGMA,
                 deformation_width: int = 64, deformation_layers: int = 2, **kwargs):
        kwargs["grad"] = "autograd"  # ∇f through D's Jacobian: no closed form
        super().__init__(*args, **kwargs)
        if self.frame != "loops":
            raise ConfigError(f"model.frame={self.frame!r}: a template shape space needs model.frame=loops (the "
                              "category's mean loops are the template's boundary)")
        if self.local:
            raise ConfigError("model.local_resolution: local codes and a template shape space are two designs; "
                              "choose one (model.local_resolution=0 here)")
        for key, v in (("deformation_frequencies", deformation_frequencies), ("deformation_width", deformation_width),
                       ("deformation_layers", deformation_layers)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"model.{key}={v!r}: must be a positive integer")
        self.deform_encoding = RandomFourierFeatures(3, deformation_frequencies, deformation_sigma,
                                                     seed=DEFORMATION_SEED)
        self.deform = MLP(self.condition_dim + self.deform_encoding.out_dim, deformation_width, deformation_layers,
                          DEFORMATION_OUTPUTS, self.net.decoder.activation)
        last = self.deform.linears[-1]
        nn.init.zeros_(last.weight)
        nn.init.zeros_(last.bias)

    def decoder_condition_dim(self) -> int:
        """The template T reads no condition: the shape enters through D and e only."""
        return 0

    @property
    def has_explicit_grad(self) -> bool:
        return False

    def deformation(self, y: torch.Tensor, condition: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """D (Bt, N, 3) and e (Bt, N) at points y (Bt, N, 3) of the frame, for the decoder's condition (Bt, C)."""
        cond = condition[:, None, :].expand(*y.shape[:-1], condition.shape[-1])
        out = self.deform(torch.cat([cond, self.deform_encoding(y)], -1))
        return out[..., :3], out[..., 3]

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor:
        if condition is None:
            raise ValueError("a template shape space needs a condition (Bt, C) for its points (Bt, N, 3)")
        y, c, _, _ = self._split(x, condition)
        d, e = self.deformation(y, c)
        return self.net(y + d) + e

    def value_and_input_grad(self, x, condition=None, create_graph: bool = True):
        raise NotImplementedError("a template shape space has no closed-form ∇f (has_explicit_grad is False)")

    def loop_correspondence(self, batch: dict) -> torch.Tensor:
        """E |Γ + D(Γ) − Γ̄|² over the batch's loop vertices, in the frame (Γ̄: the category's mean loops)."""
        condition = self.encode_condition(batch)
        loops = torch.cat(list(batch["loops"]), dim=1).to(condition)  # (Bt, n, 3), loops in order
        y, c, _, _ = self._split(loops, condition)  # the loops in their own frame
        d, _ = self.deformation(y, c)
        return (y + d - self.frame_template.to(y)).pow(2).sum(-1).mean()
