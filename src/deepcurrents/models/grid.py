"""A multiresolution feature-grid encoding with a closed-form input Jacobian.

γ(x) = [x | φ₀(x) | … | φ_{L−1}(x)]: level l holds learned F-vectors at the vertices of an R_l³ grid over
`bounds`³ (R_l = ⌊R₀ bˡ⌋, b chosen so that the last level has `max_resolution`), dense where the vertices
fit `2**log2_table_size` rows and hashed (Müller et al. 2022, instant-NGP) above; φ_l(x) interpolates the
8 vertex vectors of x's cell:

    φ_l(x) = Σ_c w_c(x) F_l[c],   w_c = Π_k s(t_k) or 1 − s(t_k),   t = frac((x − lo)/(hi − lo) · R_l)

with s(t) = t (trilinear) or s(t) = 3t² − 2t³ (smoothstep). The Jacobian is closed form,
∂φ_l/∂x_k = Σ_c ∂w_c/∂x_k F_l[c], so ∇f = (∂f/∂γ) · ∂γ/∂x needs no double backward: with x carrying no
gradient, φ and ∂φ/∂x are linear in the features and the whole current is a first-order graph in θ
(`grid_mlp_value_and_grad`).

What a current asks of the interpolation: away from Σ, ∇f must equal −α, a smooth field; trilinear φ has a ∇
that jumps across cell faces and smoothstep φ has a ∇ that vanishes at every vertex (so nested power-of-two levels
all vanish together: the raw-x input keeps a gradient there, and the default growth factor is not a power of two).
The defaults, trilinear with every level on from the start, are the better of the alternatives compared in
docs/results.md § Time to quality.
Points outside `bounds` are clamped to it (φ constant outside, ∂φ/∂x = 0 there): set bounds to U.

Coarse-to-fine activation (`coarse_to_fine_steps` > 0; after BARF, Lin et al. 2021): level l enters as
a_l(k) φ_l with a_l = (1 − cos(π · clamp(α − l, 0, 1))) / 2 and α = 1 + (L − 1) · min(k / K, 1) at training
step k of K, so only the coarsest level is on at the start and every level is fully on from step K. The
weights a live in a buffer saved with the checkpoint (the field evaluated after training is the one trained).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from deepcurrents.errors import ConfigError
from deepcurrents.fast_current import _act, _act_and_slope, _condition_bias, first_layer_delta

INTERPOLATIONS = ("linear", "smoothstep")
# Spatial-hash primes of instant-NGP (one per axis; the first is 1 so that a dense axis stays contiguous).
HASH_PRIMES = (1, 2654435761, 805459861)
# Feature initialisation U(−a, a) (instant-NGP: 1e-4): the field starts as the MLP of x alone.
INIT_SCALE = 1e-4
# The 8 corners of a cell as (8, 3) offsets in {0, 1}³.
_CORNERS = torch.tensor([[(c >> 2) & 1, (c >> 1) & 1, c & 1] for c in range(8)], dtype=torch.long)


class MultiResolutionGrid(nn.Module):
    """Learned multiresolution features, dense or hashed per level, with `forward_with_jacobian`.

    Args:
        in_dim: 3 (the interpolation is trilinear).
        levels: L. features_per_level: F.
        base_resolution, max_resolution: R₀ and R_{L−1} (cells per axis).
        log2_table_size: rows per level; a level with more vertices than that is hashed.
        bounds: (lo, hi), the box the grid covers (the domain U).
        interpolation: "linear" or "smoothstep" (see the module docstring).
        include_input: prepend x itself to the features (a smooth path for ∇f everywhere).
        lr_scale: learning-rate multiplier of the features (the optimiser reads `param._lr_scale`).
        seed: the features' initialisation.
        coarse_to_fine_steps: K of the coarse-to-fine activation (module docstring); 0: every level on throughout.
    Shapes: x (..., 3) → (..., out_dim), out_dim = 3·include_input + L·F; Jacobian (..., out_dim, 3).
    """

    def __init__(self, in_dim: int = 3, levels: int = 8, features_per_level: int = 2, base_resolution: int = 16,
                 max_resolution: int = 256, log2_table_size: int = 19, bounds=(-1.0, 1.0),
                 interpolation: str = "linear", include_input: bool = True, lr_scale: float = 1.0, seed: int = 0,
                 coarse_to_fine_steps: int = 0):
        super().__init__()
        if in_dim != 3:
            raise ConfigError(f"model.encoding.in_dim={in_dim}: the grid encoding is 3-D")
        if interpolation not in INTERPOLATIONS:
            raise ConfigError(f"model.encoding.interpolation={interpolation!r}; known: {', '.join(INTERPOLATIONS)}")
        for key, v in (("levels", levels), ("features_per_level", features_per_level),
                       ("base_resolution", base_resolution), ("log2_table_size", log2_table_size)):
            if not isinstance(v, int) or v < 1:
                raise ConfigError(f"model.encoding.{key}={v!r}: must be a positive integer")
        if max_resolution < base_resolution:
            raise ConfigError(f"model.encoding.max_resolution={max_resolution} < base_resolution={base_resolution}")
        lo, hi = (float(b) for b in bounds)
        if not hi > lo:
            raise ConfigError(f"model.encoding.bounds={list(bounds)}: needs lo < hi")
        if not lr_scale > 0:
            raise ConfigError(f"model.encoding.lr_scale={lr_scale}: must be positive")
        if not isinstance(coarse_to_fine_steps, int) or isinstance(coarse_to_fine_steps, bool) or coarse_to_fine_steps < 0:
            raise ConfigError(f"model.encoding.coarse_to_fine_steps={coarse_to_fine_steps!r}: must be a "
                              "non-negative integer (0: every level on from the start)")
        growth = math.exp((math.log(max_resolution) - math.log(base_resolution)) / max(levels - 1, 1))
        self.resolutions = [math.floor(base_resolution * growth**lv + 1e-9) for lv in range(levels)]
        table = 2**log2_table_size
        sizes = [min((r + 1) ** 3, table) for r in self.resolutions]
        self.hashed = [(r + 1) ** 3 > table for r in self.resolutions]
        offsets = [0]
        for s in sizes[:-1]:
            offsets.append(offsets[-1] + s)
        self.register_buffer("offsets", torch.tensor(offsets, dtype=torch.long), persistent=False)
        self.register_buffer("res", torch.tensor(self.resolutions, dtype=torch.long), persistent=False)
        self.sizes = sizes
        g = torch.Generator().manual_seed(seed)
        self.features = nn.Parameter((torch.rand(sum(sizes), features_per_level, generator=g) * 2 - 1) * INIT_SCALE)
        self.features._lr_scale = float(lr_scale)
        self.in_dim, self.levels, self.F = in_dim, levels, features_per_level
        self.lo, self.hi = lo, hi
        self.interpolation, self.include_input = interpolation, bool(include_input)
        self.out_dim = 3 * self.include_input + levels * features_per_level
        self.coarse_to_fine_steps = coarse_to_fine_steps
        # None (no entry in the state dict) unless used, so that a grid without it saves what it always saved
        self.register_buffer("level_weights", self.activation_at(0) if coarse_to_fine_steps else None)

    def activation_at(self, step: int) -> torch.Tensor:
        """The level weights a_l at training step `step` (module docstring). (L,) float32."""
        if not self.coarse_to_fine_steps:
            return torch.ones(self.levels)
        alpha = 1 + (self.levels - 1) * min(step / self.coarse_to_fine_steps, 1.0)
        t = (alpha - torch.arange(self.levels, dtype=torch.float64)).clamp(0, 1)
        return ((1 - torch.cos(torch.pi * t)) / 2).float()

    def set_training_step(self, step: int) -> None:
        """Called by the training loop before every step (`CurrentModule.on_train_batch_start`)."""
        if self.level_weights is not None:
            self.level_weights.copy_(self.activation_at(step))

    def _index(self, cell: torch.Tensor) -> torch.Tensor:
        """Rows of the feature table for integer vertex coordinates cell (..., L, 8, 3) → (..., L, 8)."""
        r1 = (self.res + 1).view(-1, 1)  # (L, 1)
        dense = cell[..., 0] + r1 * (cell[..., 1] + r1 * cell[..., 2])
        hashed_levels = [lv for lv, h in enumerate(self.hashed) if h]
        if hashed_levels:
            h = cell[..., 0] * HASH_PRIMES[0] ^ cell[..., 1] * HASH_PRIMES[1] ^ cell[..., 2] * HASH_PRIMES[2]
            size = torch.tensor(self.sizes, device=cell.device).view(-1, 1)
            is_hashed = torch.tensor(self.hashed, device=cell.device).view(-1, 1)
            dense = torch.where(is_hashed, torch.remainder(h, size), dense)
        return dense + self.offsets.view(-1, 1)

    def _weights(self, x: torch.Tensor, jacobian: bool):
        """Rows (..., L, 8), weights (..., L, 8) and, with `jacobian`, ∂w/∂x (..., L, 8, 3)."""
        span = self.hi - self.lo
        u = ((x.clamp(self.lo, self.hi) - self.lo) / span)[..., None, :] * self.res.to(x.dtype).view(-1, 1)
        base = torch.minimum(u.floor(), (self.res - 1).to(x.dtype).view(-1, 1))  # (..., L, 3)
        t = u - base
        if self.interpolation == "smoothstep":
            s, ds = t * t * (3 - 2 * t), 6 * t * (1 - t)
        else:
            s, ds = t, torch.ones_like(t)
        corners = _CORNERS.to(x.device)  # (8, 3)
        rows = self._index(base.long()[..., None, :] + corners)  # (..., L, 8)
        c = corners.to(x.dtype)
        factors = c * s[..., None, :] + (1 - c) * (1 - s[..., None, :])  # (..., L, 8, 3): per-axis weight
        w = factors.prod(-1)
        if not jacobian:
            return rows, w, None
        inside = ((x >= self.lo) & (x <= self.hi)).to(x.dtype)[..., None, None, :]  # clamped: no gradient
        dfac = (2 * c - 1) * (ds * (self.res.to(x.dtype).view(-1, 1) / span))[..., None, :] * inside
        # ∂w/∂x_k = dfac_k · Π_{j≠k} factors_j
        f0, f1, f2 = factors.unbind(-1)
        others = torch.stack([f1 * f2, f0 * f2, f0 * f1], -1)
        return rows, w, dfac * others

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, _ = self._encode(x, jacobian=False)  # differentiable in x too (the autograd reference)
        return h

    def forward_with_jacobian(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """γ(x) (..., E) and the Jacobian of its grid part ∂φ/∂x (..., L·F, 3) (the x part's is the identity)."""
        return self._encode(x.detach(), jacobian=True)

    # An explicit encoding (`deepcurrents.models.base.ExplicitEncoding`): the MLP's input gradient written out and
    # contracted with the grid's Jacobian.

    def mlp_value(self, field, x: torch.Tensor, condition: torch.Tensor | None = None,
                  mm_dtype: torch.dtype | None = None, local=None) -> torch.Tensor:
        return grid_mlp_value(field, x, condition, local)  # in the parameters' dtype (f enters the surface loss)

    def mlp_value_and_grad(self, field, x: torch.Tensor, condition: torch.Tensor | None = None,
                           mm_dtype: torch.dtype | None = None, local=None) -> tuple[torch.Tensor, torch.Tensor]:
        return grid_mlp_value_and_grad(field, x, condition, mm_dtype, local)

    def _encode(self, x: torch.Tensor, jacobian: bool):
        rows, w, dw = self._weights(x, jacobian)
        if self.level_weights is not None:  # a_l φ_l and a_l ∂φ_l/∂x
            a = self.level_weights.to(x.dtype)
            w = w * a[:, None]
            dw = None if dw is None else dw * a[:, None, None]
        feat = self.features[rows].to(x.dtype)  # (..., L, 8, F)
        phi = torch.einsum("...lc,...lcf->...lf", w, feat).flatten(-2)
        h = torch.cat([x, phi], -1) if self.include_input else phi
        if not jacobian:
            return h, None
        jac = torch.einsum("...lcd,...lcf->...lfd", dw, feat).flatten(-3, -2)  # (..., L·F, 3)
        return h, jac


def grid_mlp_value_and_grad(field, x: torch.Tensor, condition: torch.Tensor | None = None,
                            mm_dtype: torch.dtype | None = None, local=None) -> tuple[torch.Tensor, torch.Tensor]:
    """f and ∇_x f of f(x) = MLP([condition | γ(x)]) for an encoding with `forward_with_jacobian`.

    The MLP's input gradient is written out (δ_L = w ⊙ σ'(z_L), δ_{l−1} = (W_lᵀ δ_l) ⊙ σ'(z_{l−1}),
    ∂f/∂γ = W₁ᵀ δ₁) and contracted with the encoding's Jacobian; the condition enters z₁ as a per-item bias, local
    codes (`deepcurrents.models.local_codes.LocalBias`, or None) as a per-point term.
    Shapes: x (N, 3) or (Bt, N, 3); condition None or (Bt, C) / (1, C) → f (..., N), ∇f (..., N, 3).
    """
    enc = field.encoding
    h, jac = enc.forward_with_jacobian(x)
    weights = [lin.weight for lin in field.decoder.linears]
    biases = [lin.bias for lin in field.decoder.linears]
    mm = mm_dtype or weights[0].dtype
    cdim = field.condition_dim
    w1 = weights[0]
    w_h = w1[:, cdim:]
    z = h.to(mm) @ w_h.to(mm).t() + _condition_bias(x, condition, w1, biases[0], cdim).to(mm)
    if local is not None:
        z = z + local.value(mm)
    slopes = []
    for w, b in zip(weights[1:-1], biases[1:-1]):
        a, s = _act_and_slope(z, field.decoder.activation)
        slopes.append(s)
        z = a @ w.to(mm).t() + b.to(mm)
    a, s = _act_and_slope(z, field.decoder.activation)
    slopes.append(s)
    f = (a.to(x.dtype) @ weights[-1].t()).squeeze(-1) + biases[-1]
    delta = first_layer_delta(weights, slopes, mm)
    g_h = (delta @ w_h.to(mm)).to(x.dtype)  # ∂f/∂γ (..., N, E)
    k = 3 if enc.include_input else 0
    grad = torch.einsum("...e,...ed->...d", g_h[..., k:], jac)
    if k:
        grad = grad + g_h[..., :3]
    if local is not None:
        grad = grad + local.input_grad(delta).to(x.dtype)
    return f, grad


def grid_mlp_value(field, x: torch.Tensor, condition: torch.Tensor | None = None, local=None) -> torch.Tensor:
    """f alone for such a field (meshing, the surface loss), the condition as a first-layer bias (and local
    codes as a per-point one)."""
    h = field.encoding(x)
    linears = field.decoder.linears
    cdim = field.condition_dim
    w1 = linears[0].weight
    z = h @ w1[:, cdim:].t() + _condition_bias(x, condition, w1, linears[0].bias, cdim)
    if local is not None:
        z = z + local.value(z.dtype)
    for lin in linears[1:]:
        z = lin(_act(z, field.decoder.activation))
    return z.squeeze(-1)
