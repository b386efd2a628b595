"""The boundary-conditioned auto-decoder of shape spaces (§4.4, §5.3): f_θ(x | z_j, z_Γ1 … z_ΓB).

    condition = [z_j | E₁(Γ₁) | … | E_B(Γ_B)],   f(x) = h_θ([condition | RFF(x)])

z_j is a trainable identity code per training mesh (an `nn.Embedding`, initialised N(0, 0.1²)); E_i is the
boundary encoder of loop i (`BoundaryEncoder`, one per loop: loop i is the same anatomical boundary in every
mesh of a category). The decoder is a plain `NeuralField` with condition_dim = C, so the explicit-gradient
training path (`deepcurrents.fast_current`) applies with the condition entering as a per-shape bias.

Batch keys read by `encode_condition`: ``shape_index`` (Bt,) long, ``loops`` a list of B tensors (Bt, b_i, 3)
(the sample's augmented loops), and optionally ``codes`` (Bt, latent_dim) to use instead of the embedding
(interpolated codes, or a code being fitted to an unseen shape).

With ``frame="loops"`` (a departure from the paper, `deepcurrents.models.loop_frame`) the decoder reads its
points, and the encoders their loops, in the rigid frame that aligns the shape's loops to the category's mean
loops; the condition then carries that frame after [z | z_Γ…] as (t (3) | R (9)), and the decoder's
condition_dim stays C. The mean loops (`frame_template`, a buffer saved with the weights) come from the
training data (`set_frame_template`, called by `deepcurrents.training.build`).

With ``local_resolution`` R > 0 (a departure from the paper, after Deep Local Shapes; `deepcurrents.models.
local_codes`) each shape's code is [z | G]: the global code z (latent_dim) and a lattice G of local codes,
(R+1)³ vertices × local_features, over ``local_bounds``³ (in the loops' frame with frame="loops"), read at x
by trilinear interpolation into the decoder's first layer. The condition then carries G flat at its end, after
the frame, so interpolated and fitted codes carry their local codes with them. While training, each lattice
vertex of a training code is dropped with probability ``local_dropout`` (scaled by 1/(1 − p), as dropout is),
so the decoder cannot lean on the local codes alone.
"""

from __future__ import annotations

import torch
from torch import nn

from deepcurrents.choices import FRAMES
from deepcurrents.config.data import DEFAULT_MESH_BOUNDS
from deepcurrents.geometry.rigid import kabsch
from deepcurrents.models.boundary_encoder import (
    PAPER_BOUNDARY_CHANNELS,
    PAPER_BOUNDARY_KERNELS,
    BoundaryEncoder,
)
from deepcurrents.models.field import build_field
from deepcurrents.models.local_codes import LocalBias, LocalCodeGrid
from deepcurrents.models.loop_frame import gradient_to_world, to_frame

# The frame carried at the end of a condition with frame="loops": t (3) and R (3 × 3, row-major).
ROTATION_SIZE = 9
FRAME_SIZE = 3 + ROTATION_SIZE

# §4.4 / §5.3: identity codes of size 256 drawn from N(0, 0.1²).
PAPER_LATENT_DIM = 256
PAPER_CODE_STD = 0.1
# The local codes' box: the evaluation box of the prepared shapes.
DEFAULT_LOCAL_BOUNDS = DEFAULT_MESH_BOUNDS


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
        frame: "none" (the paper: world coordinates) or "loops" (the loops' rigid frame; see the module docstring).
        local_resolution: R, cells per axis of the local codes' lattice; 0 (the paper): no local codes.
        local_features: numbers per lattice vertex; local_std: their initialisation's std (0: all zero, the
            decoder starts as the global-code one); local_dropout: the share of lattice vertices dropped in
            training; local_bounds: the lattice's box (lo, hi).
    Shapes: forward x (Bt, N, 3), condition (Bt, C) → (Bt, N); a code is (code_dim,), code_dim = latent_dim
    (+ the lattice's size with local codes); C = latent_dim + num_loops·boundary_channels (+ FRAME_SIZE with
    frame="loops") (+ the lattice's size).
    """

    def __init__(self, encoding: nn.Module, width: int, hidden_layers: int, activation: str, num_shapes: int,
                 num_loops: int, latent_dim: int = PAPER_LATENT_DIM, boundary_channels: int = PAPER_BOUNDARY_CHANNELS,
                 boundary_kernels=PAPER_BOUNDARY_KERNELS, code_std: float = PAPER_CODE_STD, grad: str = "explicit",
                 precision: str = "fp32", compile: bool = False, code_lr_scale: float = 1.0, frame: str = "none",
                 local_resolution: int = 0, local_features: int = 16, local_std: float = 0.0,
                 local_dropout: float = 0.0, local_bounds=DEFAULT_LOCAL_BOUNDS):
        super().__init__()
        if num_shapes < 1 or num_loops < 1:
            raise ValueError(f"a shape space needs num_shapes >= 1 and num_loops >= 1, got {num_shapes}, {num_loops}")
        if frame not in FRAMES:
            raise ValueError(f"model.frame={frame!r}: one of {', '.join(FRAMES)}")
        if not 0.0 <= local_dropout < 1.0:
            raise ValueError(f"model.local_dropout={local_dropout!r}: must be in [0, 1)")
        if not local_std >= 0.0:
            raise ValueError(f"model.local_std={local_std!r}: must be >= 0")
        self.frame = frame
        if frame == "loops":  # filled from the data before training, or from a checkpoint
            self.register_buffer("frame_template", torch.zeros(0, 3))
        self.num_shapes, self.num_loops, self.latent_dim = int(num_shapes), int(num_loops), int(latent_dim)
        self.local = (LocalCodeGrid(local_resolution, local_features, local_bounds) if local_resolution else None)
        self.local_dropout = float(local_dropout)
        self.local_size = self.local.size if self.local else 0
        self.code_dim = self.latent_dim + self.local_size
        self.codes = nn.Embedding(self.num_shapes, self.code_dim)
        nn.init.normal_(self.codes.weight[:, :self.latent_dim], 0.0, code_std)
        if self.local:
            nn.init.normal_(self.codes.weight[:, self.latent_dim:], 0.0, local_std)
        if code_lr_scale != 1.0:  # the optimiser gives the codes lr × this (`CurrentModule.parameter_groups`)
            self.codes.weight._lr_scale = float(code_lr_scale)
        self.boundary_encoders = nn.ModuleList(BoundaryEncoder(boundary_channels, boundary_kernels)
                                               for _ in range(self.num_loops))
        self.condition_dim = self.latent_dim + self.num_loops * boundary_channels
        self.net = build_field(encoding, width, hidden_layers, activation, self.decoder_condition_dim(), grad,
                               precision, compile)
        # W_loc: the decoder's first-layer columns of the local codes (`models.local_codes.LocalBias`).
        self.local_proj = nn.Linear(local_features, width, bias=False) if self.local else None

    def decoder_condition_dim(self) -> int:
        """How many condition numbers the decoder f_θ reads beside its encoding (all of them here)."""
        return self.condition_dim

    @property
    def needs_frame_template(self) -> bool:
        return self.frame == "loops"

    def set_frame_template(self, template: torch.Tensor) -> None:
        """The category's mean loops (n, 3), loops concatenated in order, that every shape's frame aligns to."""
        if template.dim() != 2 or template.shape[-1] != 3 or len(template) < 3:
            raise ValueError(f"a frame template is (n >= 3, 3) loop vertices, got {tuple(template.shape)}")
        self.frame_template = template.detach().to(self.codes.weight)

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        key = prefix + "frame_template"  # its size is the category's loop vertex count, known only from the data
        if self.needs_frame_template and key in state_dict:
            self.frame_template = torch.empty_like(state_dict[key])
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def condition(self, codes: torch.Tensor, loops: list[torch.Tensor]) -> torch.Tensor:
        """[z | E₁(Γ₁) | … | E_B(Γ_B)] (| t | R with frame="loops") (| G with local codes) from codes
        (Bt, code_dim) and loops [(Bt, b_i, 3)] → (Bt, C) (C as in the class docstring)."""
        if len(loops) != self.num_loops:
            raise ValueError(f"this shape space has {self.num_loops} boundary loops per shape, got {len(loops)}")
        if codes.shape[-1] != self.code_dim:
            raise ValueError(f"this shape space's codes have {self.code_dim} numbers ({self.latent_dim} global"
                             + (f" + {self.local_size} local" if self.local else "") + f"), got {codes.shape[-1]}")
        codes, lattice = codes[..., :self.latent_dim], codes[..., self.latent_dim:]
        dtype = codes.dtype
        loops = [lp.to(dtype) for lp in loops]
        frame = []
        if self.needs_frame_template:
            if self.frame_template.numel() == 0:
                raise ValueError("model.frame=loops needs the category's mean loops (set_frame_template), and this "
                                 "model has none: train it through deepcurrents.training, or load a checkpoint")
            r, t = kabsch(torch.cat(loops, dim=1), self.frame_template)
            loops = [to_frame(lp, r, t) for lp in loops]
            frame = [t, r.flatten(1)]
        encoded = (enc(lp) for enc, lp in zip(self.boundary_encoders, loops))
        return torch.cat([codes, *encoded, *frame, lattice.to(dtype)], dim=-1)

    def _split(self, x: torch.Tensor, condition: torch.Tensor | None):
        """(points for the decoder, its condition, R or None, the local codes' term or None): with frame="loops",
        x in the condition's frame; with local codes, the lattice read at those points."""
        if condition is None:
            return x, condition, None, None
        local = None
        if self.local:
            condition, lattice = condition[..., :-self.local_size], condition[..., -self.local_size:]
        r = None
        if self.needs_frame_template:
            condition, t, r = (condition[..., :-FRAME_SIZE], condition[..., -FRAME_SIZE:-ROTATION_SIZE],
                               condition[..., -ROTATION_SIZE:])
            r = r.reshape(-1, 3, 3).detach()
            x = to_frame(x, r, t.detach())
        if self.local:
            features, slopes = self.local.interpolate(lattice, x if x.dim() == 3 else x[None])
            if x.dim() == 2:
                features, slopes = features[0], slopes[0]
            local = LocalBias(features, slopes, self.local_proj.weight)
        return x, condition, r, local

    def encode_condition(self, batch: dict) -> torch.Tensor:
        """The condition of a batch (the hook of `deepcurrents.objectives.condition_of`); training codes have
        their local codes dropped out while training (`local_dropout`)."""
        codes = batch.get("codes")
        if codes is None:
            codes = self.drop_local(self.codes(batch["shape_index"]))
        return self.condition(codes, list(batch["loops"]))

    def drop_local(self, codes: torch.Tensor) -> torch.Tensor:
        """Codes (Bt, code_dim) with each local-code vertex zeroed with probability `local_dropout` while training
        (the rest scaled by 1/(1 − p)); as given otherwise."""
        if not (self.local and self.training and self.local_dropout):
            return codes
        z, lattice = codes[:, :self.latent_dim], codes[:, self.latent_dim:]
        lattice = lattice.reshape(len(codes), self.local.vertices, self.local.features)
        keep = (torch.rand(len(codes), self.local.vertices, 1, device=codes.device) >= self.local_dropout)
        lattice = lattice * keep.to(lattice.dtype) / (1.0 - self.local_dropout)
        return torch.cat([z, lattice.flatten(1)], dim=-1)

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor:
        y, c, _, local = self._split(x, condition)
        return self.net(y, c, local=local)

    @property
    def has_explicit_grad(self) -> bool:
        return self.net.has_explicit_grad

    def value_and_input_grad(self, x, condition=None, create_graph: bool = True):
        y, c, r, local = self._split(x, condition)
        f, g = self.net.value_and_input_grad(y, c, create_graph, local=local)
        return (f, g) if r is None else (f, gradient_to_world(g, r))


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
