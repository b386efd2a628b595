"""f_θ and ∇_x f_θ of an RFF + MLP field in one pass, without a double backward.

The straightforward current (`deepcurrents.current.evaluate_current` with autograd) builds ∇f by a
backward pass with ``create_graph=True`` and then differentiates that graph again for the parameter
gradient of the mass loss: the second pass re-derives sin/cos of every Fourier feature and the
activations' second derivatives with respect to x. Here ∇f is written out by the chain rule, reusing the
forward activations (d sin = cos, d cos = −sin, softplus' = sigmoid, relu' = step):

    p = 2π x B,  h₀ = [c | sin p | cos p],  z_l = W_l h_{l−1} + b_l,  h_l = σ(z_l),  f = w·h_L + b
    δ_L = w ⊙ σ'(z_L),  δ_{l−1} = (W_lᵀ δ_l) ⊙ σ'(z_{l−1}),  g = W_1ᵀ δ_1 = [g_c | g_s | g_k]
    ∇_x f = 2π B (g_s ⊙ cos p − g_k ⊙ sin p)

The points x carry no gradient, so sin p and cos p are constants and this is an ordinary first-order
graph in θ (and in the condition c): one backward gives the parameter gradient. The condition has no
x-dependence, so it enters only z_1, as a per-item bias W_1ᶜ c (no expansion to every point), and
receives its gradient through that bias. `rff_mlp_value` is the same forward without ∇f: what
`NeuralField.forward` runs for such a field (the surface loss, meshing).

Precision: ``mm_dtype=torch.bfloat16`` runs the matrix products of the decoder (and their backward) in
bf16 with fp32 accumulation (AMX on CPU, tensor cores on CUDA). p = 2π x B, sin/cos, the input gradient's
last contraction with B, f, ∇f, and everything after (α, ∇f + α, the loss) stay in fp32: ∇f ≈ −α cancels
away from the surface, and p reaches |p| ≈ 80 where bf16 would lose the phase.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

# Activations with a closed-form derivative written in terms of the pre-activation z (`_act_and_slope`).
_ACTIVATIONS = {"softplus": F.softplus, "relu": F.relu, "silu": F.silu, "tanh": torch.tanh}
SUPPORTED_ACTIVATIONS = tuple(_ACTIVATIONS)


def _act_and_slope(z: torch.Tensor, name: str) -> tuple[torch.Tensor, torch.Tensor]:
    """σ(z) and σ'(z) from the same pre-activation (one read of z for both where possible)."""
    if name == "softplus":  # nn.Softplus(beta=1, threshold=20); its slope sigmoid(z) is 1 to fp32 above 20
        return F.softplus(z), torch.sigmoid(z)
    if name == "relu":
        return F.relu(z), (z > 0).to(z.dtype)
    if name == "silu":
        s = torch.sigmoid(z)
        return z * s, s * (1 + z * (1 - s))
    if name == "tanh":
        t = torch.tanh(z)
        return t, 1 - t * t
    raise ValueError(f"no explicit input gradient for activation {name!r}; known: {SUPPORTED_ACTIVATIONS}")


def _act(z: torch.Tensor, name: str) -> torch.Tensor:
    """σ(z) alone (a forward without the input gradient)."""
    if name not in _ACTIVATIONS:
        raise ValueError(f"unknown activation {name!r}; known: {SUPPORTED_ACTIVATIONS}")
    return _ACTIVATIONS[name](z)


def _rff_features(x: torch.Tensor, B: torch.Tensor, dtype: torch.dtype) -> tuple[torch.Tensor, torch.Tensor]:
    """sin p and cos p of p = 2π x B (computed in fp32), stored in `dtype`. (..., N, 3) → 2 × (..., N, m)."""
    p = (2 * math.pi) * (x @ B)
    return torch.sin(p).to(dtype), torch.cos(p).to(dtype)


def _rff_chain(g_s: torch.Tensor, g_k: torch.Tensor, sin_p: torch.Tensor, cos_p: torch.Tensor,
               B: torch.Tensor) -> torch.Tensor:
    """∇_x from ∂f/∂sin p and ∂f/∂cos p: 2π B (g_s cos p − g_k sin p), contracted with B in fp32."""
    dp = g_s * cos_p
    dp.addcmul_(g_k, sin_p, value=-1)
    return (2 * math.pi) * (dp.to(B.dtype) @ B.t())


def _rff_chain_backward(d_grad: torch.Tensor, sin_p: torch.Tensor, cos_p: torch.Tensor,
                        B: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Adjoints of g_s and g_k given the adjoint of ∇_x f: (2π d B) cos p and −(2π d B) sin p."""
    ddp = ((2 * math.pi) * (d_grad @ B)).to(sin_p.dtype)
    return ddp * cos_p, (ddp * sin_p).neg_()


# Optional torch.compile'd versions of the three elementwise kernels above (see `set_compile`).
_KERNELS = {"features": _rff_features, "chain": _rff_chain, "chain_backward": _rff_chain_backward}
_EAGER_KERNELS = dict(_KERNELS)


def set_compile(enabled: bool) -> None:
    """Fuse the RFF elementwise kernels with torch.compile (inductor; C++ on CPU, Triton on CUDA).

    Compiling takes tens of seconds once per process and shape; off by default and in tests.
    """
    if not enabled:
        _KERNELS.update(_EAGER_KERNELS)
        return
    for name, fn in _EAGER_KERNELS.items():
        _KERNELS[name] = torch.compile(fn, dynamic=False)


class _RFFInputGrad(torch.autograd.Function):
    """∇_x f = 2π B (g_s cos p − g_k sin p) with [g_s | g_k] = δ₁ W₁ʳᶠᶠ, as one node of the graph.

    Written by hand so that the (N, 2m) products g and their adjoints live only inside this node (autograd
    would save them and split/concatenate their gradients): its backward needs δ₁, W₁ and the features.
    Inputs: delta (..., N, W) in mm dtype, w_s and w_k (W, m) in mm dtype, sin_p/cos_p (..., N, m)
    constants, B (3, m) fp32. Output: (..., N, 3) fp32.
    """

    @staticmethod
    def forward(ctx, delta, w_s, w_k, sin_p, cos_p, B):
        ctx.save_for_backward(delta, w_s, w_k, sin_p, cos_p, B)
        return _KERNELS["chain"](delta @ w_s, delta @ w_k, sin_p, cos_p, B)

    @staticmethod
    def backward(ctx, d_grad):
        delta, w_s, w_k, sin_p, cos_p, B = ctx.saved_tensors
        q_s, q_k = _KERNELS["chain_backward"](d_grad, sin_p, cos_p, B)
        d_delta = q_s @ w_s.t() + q_k @ w_k.t()
        flat = delta.reshape(-1, delta.shape[-1]).t()
        d_ws = flat @ q_s.reshape(-1, q_s.shape[-1]) if ctx.needs_input_grad[1] else None
        d_wk = flat @ q_k.reshape(-1, q_k.shape[-1]) if ctx.needs_input_grad[2] else None
        return d_delta, d_ws, d_wk, None, None, None


def _condition_bias(x: torch.Tensor, condition: torch.Tensor | None, w1: torch.Tensor, b1: torch.Tensor,
                    cdim: int) -> torch.Tensor:
    """The first layer's bias with the condition folded in: W₁ᶜ c + b₁ as (Bt, 1, W) (b₁ (W,) without one).

    x (..., N, 3) must be batched (Bt, N, 3) when there is a condition (Bt, C) or a shared (1, C) one.
    """
    if not cdim:
        return b1
    if condition is None or condition.shape[-1] != cdim:
        raise ValueError(f"this field needs a condition of size {cdim}")
    if condition.dim() != 2 or x.dim() < 3 or condition.shape[0] not in (1, x.shape[0]):
        raise ValueError(f"a condition {tuple(condition.shape)} needs batched points (Bt, N, 3) with Bt = "
                         f"{condition.shape[0]} (or a (1, C) condition shared by all), got x {tuple(x.shape)}")
    return (condition @ w1[:, :cdim].t() + b1)[..., None, :]  # (Bt, 1, W): same for every point


def _decoder_forward(x: torch.Tensor, B: torch.Tensor, weights: list[torch.Tensor], biases: list[torch.Tensor],
                     activation: str, condition: torch.Tensor | None, mm: torch.dtype, slopes: bool, local=None):
    """The forward pass shared by `rff_mlp_value` and `rff_mlp_value_and_grad`.

    The condition enters z₁ as a per-item bias W₁ᶜ c (..., 1, W), never expanded to every point; local codes
    (`deepcurrents.models.local_codes.LocalBias`, or None) as a per-point term W_loc l(x).
    Returns f (..., N) in x's dtype, the activations' slopes σ'(z_l) (empty unless `slopes`), and what the
    input gradient reuses: sin p, cos p (..., N, m) and the RFF blocks w_s, w_k (W, m) of W₁ in `mm`.
    """
    x = x.detach()
    m = B.shape[1]
    cdim = weights[0].shape[1] - 2 * m
    # f alone runs eager: its shapes change every step (active hinge points, meshing chunks), and a
    # compiled kernel (`set_compile`) would be recompiled for each new shape.
    features = _KERNELS["features"] if slopes else _rff_features
    sin_p, cos_p = features(x, B, mm)
    w1 = weights[0]
    w_s, w_k = w1[:, cdim : cdim + m].to(mm), w1[:, cdim + m :].to(mm)
    z = sin_p @ w_s.t() + cos_p @ w_k.t()
    z = z + _condition_bias(x, condition, w1, biases[0], cdim).to(mm)
    if local is not None:
        z = z + local.value(mm)
    saved = []

    def activate(z):
        if not slopes:
            return _act(z, activation)
        a, s = _act_and_slope(z, activation)
        saved.append(s)
        return a

    for w, b in zip(weights[1:-1], biases[1:-1]):
        z = activate(z) @ w.to(mm).t() + b.to(mm)
    a = activate(z)
    # The output layer (W → 1, negligible work) in fp32: f itself enters losses through small differences.
    f = (a.to(x.dtype) @ weights[-1].t()).squeeze(-1) + biases[-1]
    return f, saved, sin_p, cos_p, w_s, w_k


def rff_mlp_value(x: torch.Tensor, B: torch.Tensor, weights: list[torch.Tensor], biases: list[torch.Tensor],
                  activation: str, condition: torch.Tensor | None = None,
                  mm_dtype: torch.dtype | None = None, local=None) -> torch.Tensor:
    """f alone (the surface loss, meshing): as `rff_mlp_value_and_grad` without ∇f. (..., N, 3) → (..., N).

    Same function as MLP([condition | sin | cos]); the saving is the condition's per-point product (and,
    while training, its per-point gradient) of the concatenated form.
    """
    f, *_ = _decoder_forward(x, B, weights, biases, activation, condition, mm_dtype or weights[0].dtype, False,
                             local)
    return f


def first_layer_delta(weights: list[torch.Tensor], slopes: list[torch.Tensor], mm: torch.dtype) -> torch.Tensor:
    """δ₁ = ∂f/∂z₁ from the output back, reusing the forward slopes: δ_L = w ⊙ σ'(z_L),
    δ_{l−1} = (W_lᵀ δ_l) ⊙ σ'(z_{l−1}). weights: the decoder's layers (the last (1, W)); slopes (..., N, W) each."""
    g = weights[-1].to(mm)  # (1, W): ∂f/∂h_L
    for w, s in zip(reversed(weights[1:-1]), reversed(slopes[1:])):
        g = (g * s) @ w.to(mm)
    return g * slopes[0]


def rff_mlp_value_and_grad(x: torch.Tensor, B: torch.Tensor, weights: list[torch.Tensor],
                           biases: list[torch.Tensor], activation: str, condition: torch.Tensor | None = None,
                           mm_dtype: torch.dtype | None = None, local=None) -> tuple[torch.Tensor, torch.Tensor]:
    """f and ∇_x f of f(x) = MLP([condition | sin 2πxB | cos 2πxB]).

    Args:
        x: (N, 3) or (Bt, N, 3) points (no gradient is taken with respect to them).
        B: (3, m) RFF projection (a buffer).
        weights, biases: the decoder's Linear layers in order; weights[0] is (W, C + 2m), the last (1, W).
        activation: name of the hidden activation (see `SUPPORTED_ACTIVATIONS`).
        condition: None, or (Bt, C) codes (x then batched (Bt, N, 3)).
        mm_dtype: dtype of the decoder's matrix products (None: the parameters' dtype).
        local: None, or local codes' first-layer term (`deepcurrents.models.local_codes.LocalBias`).
    Returns:
        f (..., N) and ∇f (..., N, 3), both in x's dtype, differentiable in the weights and the condition.
    """
    mm = mm_dtype or weights[0].dtype
    f, slopes, sin_p, cos_p, w_s, w_k = _decoder_forward(x, B, weights, biases, activation, condition, mm, True,
                                                         local)
    # Input gradient, from the output back to the Fourier features, reusing the forward slopes.
    delta = first_layer_delta(weights, slopes, mm)
    grad = _RFFInputGrad.apply(delta, w_s, w_k, sin_p, cos_p, B)
    if local is not None:
        grad = grad + local.input_grad(delta)
    return f, grad.to(x.dtype)


def decoder_layers(field) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """The weights and biases of `field.decoder`'s Linear layers, in order."""
    linears = field.decoder.linears
    return [lin.weight for lin in linears], [lin.bias for lin in linears]


def field_value(field, x: torch.Tensor, condition: torch.Tensor | None = None,
                mm_dtype: torch.dtype | None = None, local=None) -> torch.Tensor:
    """f of a `NeuralField` with an explicit path: its encoding's `mlp_value` (`models.base.ExplicitEncoding`;
    `local` is passed only when given, so that an encoding without local-code support keeps working)."""
    condition = condition if field.condition_dim else None
    if local is None:
        return field.encoding.mlp_value(field, x, condition, mm_dtype)
    return field.encoding.mlp_value(field, x, condition, mm_dtype, local)


def field_value_and_grad(field, x: torch.Tensor, condition: torch.Tensor | None = None,
                         mm_dtype: torch.dtype | None = None, local=None) -> tuple[torch.Tensor, torch.Tensor]:
    """f and ∇f of a `NeuralField` with an explicit path: its encoding's `mlp_value_and_grad` (`local` as above)."""
    condition = condition if field.condition_dim else None
    if local is None:
        return field.encoding.mlp_value_and_grad(field, x, condition, mm_dtype)
    return field.encoding.mlp_value_and_grad(field, x, condition, mm_dtype, local)

