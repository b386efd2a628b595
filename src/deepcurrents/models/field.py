"""The neural field f_θ(x [, condition]) = h_θ([condition | γ(x)]) (Figure 2 of the paper)."""

from __future__ import annotations

import torch
from torch import nn

from deepcurrents import fast_current
from deepcurrents.choices import GRAD_MODES, PRECISIONS
from deepcurrents.models.base import ExplicitEncoding
from deepcurrents.models.mlp import MLP

# How ∇_x f is computed while training (see `deepcurrents.fast_current`):
#   explicit: chain rule written out, reusing forward activations; the loss's backward is first order.
#   autograd: torch.autograd.grad(create_graph=True), then a double backward (the reference).
# Precision of the decoder's matrix products while training (evaluation always runs fp32):
#   fp32, bf16 (fp32 accumulation; AMX on CPUs, tensor cores on GPUs), or auto (see `resolve_precision`).


def _cpu_has_amx_bf16() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            return "amx_bf16" in f.read()
    except OSError:
        return False


def resolve_precision(precision: str, device: torch.device) -> torch.dtype | None:
    """The matmul dtype for a precision setting on a device (None: the parameters' dtype, fp32).

    auto: bf16 on CUDA devices with bf16 support and on CPUs with AMX-BF16; fp32 elsewhere (a CPU without
    AMX runs bf16 products no faster than fp32). See bench_results/README.md for speed and quality.
    """
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; known: {', '.join(PRECISIONS)}")
    if precision == "auto":
        if device.type == "cuda":
            precision = "bf16" if torch.cuda.is_bf16_supported() else "fp32"
        else:
            precision = "bf16" if device.type == "cpu" and _cpu_has_amx_bf16() else "fp32"
    return torch.bfloat16 if precision == "bf16" else None


def describe_precision(precision: str, device: torch.device) -> str:
    """One line saying what a precision setting resolves to on a device, and why (for logs and benchmarks)."""
    dtype = resolve_precision(precision, device)
    name = "bf16" if dtype == torch.bfloat16 else "fp32"
    if precision != "auto":
        return f"precision={precision}: {name} decoder products while training"
    if device.type == "cuda":
        why = "this GPU supports bf16" if dtype == torch.bfloat16 else "this GPU has no bf16 support"
    elif dtype == torch.bfloat16:
        why = "this CPU has AMX-BF16: bf16 products ~7x fp32"
    else:
        why = "this CPU has no AMX-BF16, where bf16 products are emulated and slower than fp32"
    return f"precision=auto: {name} decoder products while training ({why})"


class NeuralField(nn.Module):
    """f_θ: an input encoding γ followed by an MLP decoder h_θ, optionally conditioned on a code.

    Args:
        encoding: module mapping (..., 3) → (..., E), e.g. `RandomFourierFeatures`.
        decoder: module mapping (..., C + E) → (..., 1), e.g. `MLP`.
        condition_dim: C, the size of the conditioning vector (0 for a single surface).
        grad: "explicit" or "autograd" (see `GRAD_MODES`); explicit falls back to autograd for encodings
            or activations it does not know.
        precision: matmul precision of the explicit path while training (see `PRECISIONS`).
        compile: torch.compile the explicit path's elementwise kernels (slow first step; CPU and CUDA).
    Shapes: x (N, 3) or (B, N, 3); condition None or (B, C) → f (N,) or (B, N).
    """

    def __init__(self, encoding: nn.Module, decoder: nn.Module, condition_dim: int = 0,
                 grad: str = "explicit", precision: str = "fp32", compile: bool = False):
        super().__init__()
        if grad not in GRAD_MODES:
            raise ValueError(f"unknown grad mode {grad!r}; known: {', '.join(GRAD_MODES)}")
        resolve_precision(precision, torch.device("cpu"))  # validate the name early
        self.encoding, self.decoder, self.condition_dim = encoding, decoder, condition_dim
        self.grad_mode, self.precision, self.compile_kernels = grad, precision, bool(compile)

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None, local=None) -> torch.Tensor:
        """f (..., N); local: None, or local codes' first-layer term (`models.local_codes.LocalBias`)."""
        if self.has_explicit_grad and not x.requires_grad:
            # Same function, with the condition as a per-item bias of the first layer instead of a
            # per-point concatenation; in the parameters' dtype whatever `precision` says (f enters the
            # surface loss through small differences).
            # Points that require grad (an autograd ∇f) take the concatenated form below.
            return fast_current.field_value(self, x, condition, local=local)
        h = self.encoding(x)
        if self.condition_dim:
            if condition is None or condition.shape[-1] != self.condition_dim:
                raise ValueError(f"this field needs a condition of size {self.condition_dim}")
            cond = condition[:, None, :].expand(*h.shape[:-1], self.condition_dim)
            h = torch.cat([cond, h], dim=-1)
        return self.decoder(h, None if local is None else local.value(h.dtype)).squeeze(-1)

    @property
    def has_explicit_grad(self) -> bool:
        """Whether `value_and_input_grad` applies: grad == "explicit", an explicit encoding
        (`models.base.ExplicitEncoding`: RFF, the grid), an MLP decoder, an activation of `fast_current`'s."""
        return (self.grad_mode == "explicit" and isinstance(self.encoding, ExplicitEncoding)
                and isinstance(self.decoder, MLP) and self.decoder.activation in fast_current.SUPPORTED_ACTIVATIONS)

    def value_and_input_grad(self, x: torch.Tensor, condition: torch.Tensor | None = None,
                             create_graph: bool = True, local=None) -> tuple[torch.Tensor, torch.Tensor]:
        """f(x) and ∇_x f(x) without a double backward (`deepcurrents.fast_current`).

        With create_graph both are differentiable in the parameters (and the condition) in a first-order
        graph, at the configured training precision; without it they are computed in fp32 under no_grad.
        Shapes: as `forward`, plus ∇f (..., N, 3).
        """
        if not create_graph:
            with torch.no_grad():
                return fast_current.field_value_and_grad(self, x, condition, None, local)
        if self.compile_kernels:
            fast_current.set_compile(True)
        mm = resolve_precision(self.precision, x.device)
        return fast_current.field_value_and_grad(self, x, condition, mm, local)


def build_field(encoding: nn.Module, width: int, hidden_layers: int, activation: str,
                condition_dim: int = 0, grad: str = "explicit", precision: str = "fp32",
                compile: bool = False) -> NeuralField:
    """The paper's f_θ from an encoding and decoder sizes (the decoder's input size is derived)."""
    decoder = MLP(encoding.out_dim + condition_dim, width, hidden_layers, 1, activation)
    return NeuralField(encoding, decoder, condition_dim, grad, precision, compile)
