"""Local codes of a shape space (after Deep Local Shapes, Chabra et al. 2020; Local Implicit Grids, Jiang et al. 2020).

Beside its global identity code z, each shape carries a coarse lattice G of latent vectors over the box, read
at x by trilinear interpolation:

    l(x) = Σ_c w_c(x) G[v_c(x)],    G ∈ R^{(R+1)³ × F},   w_c = Π_k t_k or 1 − t_k,   t = frac((x − lo)/(hi − lo) · R)

R cells per axis (`resolution`), F features per vertex (`features`). l(x) enters the decoder's first layer as
W_loc l(x), which is the same function as concatenating l(x) to the decoder's input, and its x-derivative
∂l/∂x = Σ_c ∂w_c/∂x G[v_c] enters ∇f in closed form as δ₁ · W_loc ∂l/∂x (`LocalBias.input_grad`), so the
explicit current (`deepcurrents.fast_current`) keeps its first-order graph. Points outside the box are clamped to
it (l constant outside, ∂l/∂x = 0 there), as the feature grid does (`deepcurrents.models.grid`).

The lattice of a shape is stored flat, (Bt, (R+1)³·F), at the end of its code, so every tool that handles codes
(interpolation, fitting, the prior, checkpoints) handles the local codes with no change.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from deepcurrents.config.run import MAX_LOCAL_CELLS
from deepcurrents.errors import ConfigError

# The 8 corners of a cell as (8, 3) offsets in {0, 1}³.
_CORNERS = torch.tensor([[(c >> 2) & 1, (c >> 1) & 1, c & 1] for c in range(8)], dtype=torch.long)


@dataclass
class LocalBias:
    """W_loc l(x) as a first-layer term of the decoder, and its contribution to ∇f.

    features l (..., N, F) and slopes ∂l/∂x (..., N, 3, F) (fp32 or wider); proj W_loc (W, F).
    """

    features: torch.Tensor
    slopes: torch.Tensor
    proj: torch.Tensor

    def value(self, dtype: torch.dtype | None = None) -> torch.Tensor:
        """W_loc l(x): (..., N, W), in `dtype` (None: W_loc's)."""
        z = self.features.to(self.proj.dtype) @ self.proj.t()
        return z if dtype is None else z.to(dtype)

    def input_grad(self, delta: torch.Tensor) -> torch.Tensor:
        """δ₁ · W_loc ∂l/∂x from δ₁ = ∂f/∂z₁ (..., N, W): (..., N, 3) in W_loc's dtype."""
        g = delta.to(self.proj.dtype) @ self.proj  # ∂f/∂l (..., N, F)
        return torch.einsum("...kf,...f->...k", self.slopes.to(g.dtype), g)


class LocalCodeGrid:
    """The lattice of local codes over the box `bounds`³: `resolution` cells per axis, `features` per vertex.

    Shapes: a lattice (Bt, size) or (1, size) flat, size = (resolution + 1)³ · features; points (Bt, N, 3).
    """

    def __init__(self, resolution: int, features: int, bounds=(-1.0, 1.0)):
        for key, v in (("resolution", resolution), ("features", features)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"model.local_{key}={v!r}: must be a positive integer")
        if resolution > MAX_LOCAL_CELLS:
            raise ConfigError(f"model.local_resolution={resolution}: at most {MAX_LOCAL_CELLS} cells per axis "
                              "(local codes are coarse part-sized cells; a fine lattice is the feature grid, model=grid)")
        lo, hi = (float(b) for b in bounds)
        if not hi > lo:
            raise ConfigError(f"model.local_bounds={list(bounds)}: needs lo < hi")
        self.resolution, self.features, self.lo, self.hi = int(resolution), int(features), lo, hi
        self.vertices = (self.resolution + 1) ** 3
        self.size = self.vertices * self.features

    def vertex_positions(self) -> torch.Tensor:
        """The lattice's vertices (V, 3) in the order of the flat lattice's rows."""
        t = torch.linspace(self.lo, self.hi, self.resolution + 1)
        return torch.stack(torch.meshgrid(t, t, t, indexing="ij"), -1).reshape(-1, 3)

    def interpolate(self, lattice: torch.Tensor, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """l(x) (Bt, N, F) and ∂l/∂x (Bt, N, 3, F) of flat lattices (Bt or 1, size) at points (Bt, N, 3).

        Differentiable in the lattice, and in x through l (the autograd reference path).
        """
        if lattice.shape[-1] != self.size:
            raise ValueError(f"a local-code lattice here has {self.size} numbers, got {lattice.shape[-1]}")
        if x.dim() == 2:
            x = x[None]
        r = self.resolution
        dtype = torch.promote_types(lattice.dtype, torch.float32)  # bf16 lattices are read in fp32
        grid = lattice.reshape(lattice.shape[0], self.vertices, self.features).to(dtype)
        u = ((x.to(dtype) - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0) * r
        inside = ((u > 0) & (u < r)).to(u.dtype)  # clamped coordinates have no x-derivative
        cell = u.detach().floor().clamp(max=r - 1).long()  # (Bt, N, 3)
        t = u - cell.to(u.dtype)
        corners = cell[..., None, :] + _CORNERS.to(x.device)  # (Bt, N, 8, 3)
        rows = (corners[..., 0] * (r + 1) + corners[..., 1]) * (r + 1) + corners[..., 2]  # (Bt, N, 8)
        pick = _CORNERS.to(x.device, torch.bool)  # (8, 3): which factor, t or 1 − t, each axis takes
        factors = torch.where(pick, t[..., None, :], 1 - t[..., None, :])  # (Bt, N, 8, 3)
        w = factors.prod(-1)  # (Bt, N, 8)
        # ∂w_c/∂u_k = ±Π_{j≠k} factor_j: the sign is + where the corner takes t_k.
        sign = pick.to(u.dtype) * 2 - 1
        others = torch.stack([factors[..., [1, 2]].prod(-1), factors[..., [0, 2]].prod(-1),
                              factors[..., [0, 1]].prod(-1)], -1)
        dw = (sign * others * (inside * (r / (self.hi - self.lo)))[..., None, :]).detach()  # (Bt, N, 8, 3)
        bt = max(grid.shape[0], x.shape[0])
        grid = grid.expand(bt, -1, -1)
        values = torch.gather(grid, 1, rows.expand(bt, -1, -1).reshape(bt, -1, 1).expand(-1, -1, self.features))
        values = values.reshape(bt, rows.shape[1], 8, self.features)  # (Bt, N, 8, F)
        features = torch.einsum("bnc,bncf->bnf", w.expand(bt, -1, -1), values)
        slopes = torch.einsum("bnck,bncf->bnkf", dw.expand(bt, -1, -1, -1), values)
        return features, slopes
