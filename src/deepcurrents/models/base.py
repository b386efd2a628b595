"""What a field and an encoding provide: the protocols the current, the explicit fast path and new encodings use.

A **field** is f_θ, a scalar on R³ (or R² for the planar case), optionally conditioned on a code:

    forward(x, condition=None) -> f                   x (N, d) or (B, N, d), condition None or (B, C) → (N,) / (B, N)
    has_explicit_grad -> bool                         whether value_and_input_grad is closed-form (no double backward)
    value_and_input_grad(x, condition=None, create_graph=True) -> (f, ∇f)     ∇f (..., N, d)

`deepcurrents.current.evaluate_current` forms ω = ∇f + α from either path: `value_and_input_grad` when
`has_explicit_grad`, else autograd through `forward`. `NeuralField` (encoding + MLP), `ShapeSpaceField` (a
`NeuralField` conditioned on identity and boundary codes) and `FixedCondition` (one shape of a shape space)
are fields; a **conditioned field** also encodes a batch's condition (`ConditionedField`).

An **encoding** γ maps points to features for the MLP decoder (`forward(x) -> (..., out_dim)`). An encoding
that knows f and ∇f of `MLP([condition | γ(x)])` in closed form is an **explicit encoding**: it provides
`mlp_value` and `mlp_value_and_grad`, and `NeuralField` then trains without a double backward
(`deepcurrents.fast_current`). `RandomFourierFeatures` and `MultiResolutionGrid` are explicit encodings;
`IdentityEncoding` (the no-RFF ablation) is not, and its fields take the autograd path.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import torch


@runtime_checkable
class Field(Protocol):
    """f_θ (see the module docstring)."""

    condition_dim: int

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor: ...

    @property
    def has_explicit_grad(self) -> bool: ...

    def value_and_input_grad(self, x: torch.Tensor, condition: torch.Tensor | None = None,
                             create_graph: bool = True) -> tuple[torch.Tensor, torch.Tensor]: ...


@runtime_checkable
class ConditionedField(Field, Protocol):
    """A field of a shape space: the condition (B, C) of codes (B, latent) and loops [(B, b_i, 3)], or of a batch."""

    def condition(self, codes: torch.Tensor, loops: list[torch.Tensor]) -> torch.Tensor: ...

    def encode_condition(self, batch: dict) -> torch.Tensor: ...


@runtime_checkable
class Encoding(Protocol):
    """γ: (..., d) → (..., out_dim)."""

    out_dim: int

    def forward(self, x: torch.Tensor) -> torch.Tensor: ...


@runtime_checkable
class ExplicitEncoding(Encoding, Protocol):
    """An encoding with closed-form f and ∇f of `field` = MLP([condition | γ(x)]) (`field.decoder` an `MLP`).

    mlp_value(field, x, condition, mm_dtype, local) -> f (..., N); mlp_value_and_grad(...) -> (f, ∇f (..., N, d)),
    both differentiable in the parameters (and the condition); mm_dtype: the decoder's matmul dtype (None: the
    parameters'); local (optional: passed only to an encoding that serves a field with local codes): a per-point
    first-layer term with its own input gradient (`deepcurrents.models.local_codes.LocalBias`)."""

    def mlp_value(self, field, x: torch.Tensor, condition: torch.Tensor | None = None,
                  mm_dtype: torch.dtype | None = None, local=None) -> torch.Tensor: ...

    def mlp_value_and_grad(self, field, x: torch.Tensor, condition: torch.Tensor | None = None,
                           mm_dtype: torch.dtype | None = None, local=None) -> tuple[torch.Tensor, torch.Tensor]: ...
