"""What the viewer shows of a checkpoint, with no browser involved: a `CurrentView` turns a `ViewState` (the
sliders and per-loop edits) into loops, an extracted surface (with the parts pruning and trimming removed),
a slice of |ω| and f, and the run's target mesh and metrics.

- `SingleCurrentView`: a minimal surface or a single-surface reconstruction (its Γ is the run's own);
- `ShapeSpaceView`: a boundary-conditioned shape space. Shapes A and B are training shapes (their codes) or
  held-out meshes of the run (codes fitted on first use, network frozen); the state blends their codes
  (`code_t`) and their loops vertex by vertex (`boundary_t`), then applies each loop's `LoopEdit`; the boundary
  encoder reads the edited loops, and α is the Biot–Savart form of the same loops.

`open_view(ckpt)` picks the view from the run config saved in the checkpoint.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from deepcurrents import applications
from deepcurrents.checkpoint import CheckpointError, load_field
from deepcurrents.cli import user_error_in
from deepcurrents.code_fitting import fit_code
from deepcurrents.config.mesh import PAPER_PRUNE_DELTA
from deepcurrents.errors import ConfigError
from deepcurrents.evaluation.reconstruction import orient_like_current
from deepcurrents.evaluation.shape_space import fixed_shape
from deepcurrents.geometry.biot_savart import loops_to_segments
from deepcurrents.geometry.loops import LoopEdit, blend_loops, edit_loop
from deepcurrents.mesh_comparison import boundary_error
from deepcurrents.meshing import DEFAULT_CHUNK, MeshingError, current_at, extract_surface
from deepcurrents.surface_rims import check_rims, rim_warnings

# |ω| colour scale of the slice: log10 from δ/10 (well inside what pruning removes) up to this quantile of the
# slice, so that the wire's 1/r singularity does not wash out the sheet.
SLICE_OMEGA_QUANTILE = 0.99
# Run metrics shown in the viewer's panel, when the run wrote them (metrics.json beside checkpoints/).
SHOWN_METRICS = ("chamfer_target_to_recon", "chamfer_recon_to_target", "boundary_error", "normal_consistency",
                 "heldout/chamfer_target_to_recon", "code_usage", "mesh_area_rel_error", "mass_area_rel_error",
                 "mean_distance", "train_seconds", "step")


@dataclass
class ViewState:
    """The controls of the viewer. shape_a, shape_b: labels of `ShapeSpaceView.shapes`; code_t, boundary_t in
    [0, 1]: the Figure 5 axes (0 = A, 1 = B); edits: one `LoopEdit` per loop (applied after the blend)."""

    shape_a: str = ""
    shape_b: str = ""
    code_t: float = 0.0
    boundary_t: float = 0.0
    edits: list[LoopEdit] = field(default_factory=list)


@dataclass
class ViewMesh:
    """An extracted surface as the viewer draws it. vertices (V, 3), faces (F, 3) oriented along −ω; removed_*:
    the rest of the level set (trimmed and pruned); loops [(b_i, 3)]: the Γ it was meshed for."""

    vertices: np.ndarray
    faces: np.ndarray
    removed_vertices: np.ndarray
    removed_faces: np.ndarray
    loops: list[np.ndarray]
    resolution: int
    seconds: float
    boundary_error: float = math.nan
    note: str = ""

    def digest(self) -> str:
        """A short hash of the vertex positions (float32): equal digests mean the same surface."""
        return hashlib.sha1(np.ascontiguousarray(self.vertices, np.float32).tobytes()).hexdigest()[:12]


@dataclass
class SliceImage:
    """The current on the plane {x_axis = offset} over the mesh box: f and |ω| (n, n), row 0 at the top of the
    image (the largest value of the plane's second coordinate), columns along its first. axes: the two world
    axes (u, v) of the image's columns and rows; level: s, the level the surface is extracted at."""

    f: np.ndarray
    omega: np.ndarray
    axis: int
    offset: float
    axes: tuple[int, int]
    bounds: tuple[float, float]
    level: float


def plane_points(axis: int, offset: float, bounds, n: int) -> tuple[np.ndarray, tuple[int, int]]:
    """Pixel centres (n·n, 3) of an n × n image of the plane {x_axis = offset} spanning bounds² in the other two
    axes (u, v) = the next two in cyclic order; row-major, row 0 at v = hi."""
    if axis not in (0, 1, 2):
        raise ConfigError(f"slice axis {axis}: must be 0, 1 or 2 (x, y, z)")
    lo, hi = bounds
    u_axis, v_axis = (axis + 1) % 3, (axis + 2) % 3
    c = lo + (np.arange(n) + 0.5) * (hi - lo) / n
    vv, uu = np.meshgrid(c[::-1], c, indexing="ij")
    p = np.empty((n * n, 3))
    p[:, axis], p[:, u_axis], p[:, v_axis] = offset, uu.ravel(), vv.ravel()
    return p, (u_axis, v_axis)


def slice_colors(img: SliceImage, quantity: str, prune_delta: float = PAPER_PRUNE_DELTA) -> np.ndarray:
    """(n, n, 3) uint8 colours: |ω| on a log scale from δ/10 (magma), or f − s on a diverging scale centred on the
    level (coolwarm: the surface is where blue meets red)."""
    from matplotlib import colormaps

    if quantity == "omega":
        lo = math.log10(prune_delta / 10)
        hi = max(math.log10(max(float(np.quantile(img.omega, SLICE_OMEGA_QUANTILE)), 1e-30)), lo + 1)
        t = (np.log10(np.maximum(img.omega, 1e-30)) - lo) / (hi - lo)
        rgb = colormaps["magma"](np.clip(t, 0, 1))
    elif quantity == "f":
        d = img.f - img.level
        span = max(float(np.quantile(np.abs(d), SLICE_OMEGA_QUANTILE)), 1e-12)
        rgb = colormaps["coolwarm"](np.clip(0.5 + 0.5 * d / span, 0, 1))
    else:
        raise ConfigError(f"slice quantity {quantity!r}: must be 'omega' or 'f'")
    return (255 * rgb[..., :3]).astype(np.uint8)


def read_run_metrics(run_dir: Path) -> dict:
    """The numbers of the run's <run_dir>/metrics.json, those of `SHOWN_METRICS` first; {} when the run wrote
    none or it is unreadable."""
    path = Path(run_dir) / "metrics.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    nums = {k: v for k, v in data.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    return {**{k: nums[k] for k in SHOWN_METRICS if k in nums}, **nums}


class CurrentView:
    """The common part of the views: meshing and slicing of one (field, Γ) pair. Subclasses provide
    `_current(state)` → (single-shape field, segments (S, 2, 3), boundary vertices, loops [(b_i, 3) numpy])."""

    kind = "current"

    def __init__(self, ckpt: Path, field, cfg):
        self.ckpt, self.field, self.cfg = Path(ckpt), field, cfg
        self.run_dir = self.ckpt.resolve().parent.parent  # <run>/checkpoints/last.ckpt
        mesh = cfg.get("mesh") or {}
        self.prune_delta = float(mesh.get("prune_delta", PAPER_PRUNE_DELTA))
        self.prune_relative = float(mesh.get("prune_relative", 0.0))  # reconstruction presets (meshing.py)
        self.trim = bool(mesh.get("trim_outside_boundary", True))
        self.level_blend_radius = float(mesh.get("level_blend_radius", 0.0))  # the run's (meshing.py)
        self.run_metrics = read_run_metrics(self.run_dir)
        self.name = str(cfg.get("task_name", self.ckpt.parent.parent.name))
        self.bounds: tuple[float, float] = (-1.0, 1.0)

    def default_state(self) -> ViewState:
        return ViewState(edits=[LoopEdit() for _ in range(self.num_loops)])

    @property
    def num_loops(self) -> int:
        return len(self._current(ViewState())[3])

    def loops(self, state: ViewState) -> list[np.ndarray]:
        return self._current(state)[3]

    def target(self, state: ViewState) -> tuple[np.ndarray, np.ndarray, str] | None:
        """(vertices, faces, label) of the mesh the run was trained to reproduce, if it has one."""
        return None

    def mesh(self, state: ViewState, resolution: int, adaptive: bool = False) -> ViewMesh:
        """The surface of the state's current at `resolution`³ (adaptive: fine only near the level set)."""

        t0 = time.perf_counter()
        one, seg, bverts, loops = self._current(state)
        empty = np.zeros((0, 3)), np.zeros((0, 3), np.int64)
        try:
            surf = extract_surface(one, seg, resolution, self.bounds, self.prune_delta, self.trim,
                                   level_points=bverts, adaptive=adaptive, keep_removed=True,
                                   prune_relative=self.prune_relative, level_blend_radius=self.level_blend_radius)
        except MeshingError as e:
            return ViewMesh(*empty, *empty, loops, resolution, time.perf_counter() - t0, note=str(e))
        v, f = np.asarray(surf.mesh.vertices), np.asarray(surf.mesh.faces)
        if len(f):
            f = orient_like_current(one, seg, v, f)
        rv, rf = np.asarray(surf.removed.vertices), np.asarray(surf.removed.faces)
        err = boundary_error(v, f, seg.detach().cpu().numpy())["boundary_error"] if len(f) else math.nan
        note = "" if len(f) else f"empty: |ω| below δ = {self.prune_delta:g} (or the relative threshold) everywhere"
        if len(f):  # a loop without a rim or a closed piece, said under the mesh (not logged at every change)
            note = "  \n".join(rim_warnings(check_rims(v, f, loops, surf.cell).metrics(), "this surface"))
        return ViewMesh(v, f, rv, rf, loops, resolution, time.perf_counter() - t0, err, note)

    def slice(self, state: ViewState, axis: int, offset: float, n: int) -> SliceImage:
        """f and |ω| on an n × n image of the plane {x_axis = offset}."""
        one, seg, bverts, _ = self._current(state)
        p = next(one.parameters())
        pts, axes = plane_points(axis, offset, self.bounds, n)
        x = torch.as_tensor(pts, dtype=p.dtype, device=p.device)
        f, _, w = current_at(one, x, seg.to(x), None, DEFAULT_CHUNK)
        with torch.no_grad():
            level = float(one(bverts.to(x), None).mean())
        return SliceImage(f.detach().cpu().numpy().reshape(n, n), w.norm(dim=-1).detach().cpu().numpy().reshape(n, n),
                          axis, float(offset), axes, self.bounds, level)

    def _current(self, state: ViewState):
        raise NotImplementedError


class SingleCurrentView(CurrentView):
    """A minimal surface or a reconstruction: one field, the run's own Γ (the state's blends and edits do not
    apply: f was trained for this Γ only)."""

    def __init__(self, ckpt, field, cfg, datamodule, kind: str):
        super().__init__(ckpt, field, cfg)
        self.kind = kind
        self.dm = datamodule
        if hasattr(datamodule, "target"):  # reconstruction
            t = datamodule.target
            self._loops = [t.vertices[lp].double() for lp in t.loops]
            self.bounds = tuple(datamodule.mesh_bounds)
            self._target = (t.vertices.numpy(), t.faces.numpy(), t.name)
        else:
            self._loops = [lp.double() for lp in datamodule.boundary.loops]
            self.bounds = tuple(datamodule.domain)
            self._target = None

        p = next(field.parameters())
        self._seg, self._bverts = loops_to_segments(self._loops).to(p), torch.cat(self._loops).to(p)

    def target(self, state):
        return self._target

    def _current(self, state):
        return self.field, self._seg, self._bverts, [lp.numpy() for lp in self._loops]


class ShapeSpaceView(CurrentView):
    """A shape space: shapes are training shapes ("shape i") and the run's held-out meshes ("held-out j")."""

    kind = "shape space"

    def __init__(self, ckpt, field, cfg, datamodule):
        super().__init__(ckpt, field, cfg)
        self.dm = datamodule
        self.evaluation = applications.eval_settings_of(cfg).checked(datamodule)  # the run's held-out fits
        self.bounds = tuple(datamodule.mesh_bounds)
        self.train_labels = [f"shape {i}" for i in range(field.num_shapes)]
        self.heldout_labels = [f"held-out {int(j)}" for j in self.evaluation.heldout_shapes]
        self.shapes = self.train_labels + self.heldout_labels
        self._codes: dict[str, torch.Tensor] = {
            lb: field.codes.weight.detach()[i] for i, lb in enumerate(self.train_labels)}
        self._items: dict[str, dict] = {}

    def default_state(self) -> ViewState:
        b = self.shapes[1] if len(self.shapes) > 1 else self.shapes[0]
        return ViewState(self.shapes[0], b, 0.0, 0.0, [LoopEdit() for _ in range(self.field.num_loops)])

    @property
    def num_loops(self) -> int:
        return self.field.num_loops

    def index(self, label: str) -> int:
        """The category index of a shape label."""
        if label not in self.shapes:
            raise ConfigError(f"shape {label!r}: not one of this shape space's shapes ({', '.join(self.shapes)})")
        return int(label.split()[-1])

    def item(self, label: str) -> dict:
        if label not in self._items:
            self._items[label] = self.dm.category[self.index(label)]
        return self._items[label]

    def is_fitted(self, label: str) -> bool:
        return label in self._codes

    def code(self, label: str) -> torch.Tensor:
        """The shape's code (code_dim,); a held-out mesh's is fitted on first use (network frozen, the run's
        eval.fit_* settings) and kept."""
        if label not in self._codes:
            self.index(label)
            code, _ = fit_code(self.field, self.item(label), dict(self.dm.sample_kw), seed=self.dm.seed,
                               **self.evaluation.fit_kw)
            self._codes[label] = code.detach()
        return self._codes[label]

    def shape_loops(self, label: str) -> list[np.ndarray]:
        it = self.item(label)
        return [it["vertices"][lp].double().numpy() for lp in it["loops"]]

    def target(self, state):
        it = self.item(state.shape_a)
        return it["vertices"].double().numpy(), it["faces"].numpy(), f"mesh of {state.shape_a}"

    def loops(self, state: ViewState) -> list[np.ndarray]:
        return self.blended_loops(state)

    def blended_loops(self, state: ViewState) -> list[np.ndarray]:
        """Γ of the state: (1 − t) Γ_A + t Γ_B vertex by vertex, then each loop's edit."""
        blend = blend_loops(self.shape_loops(state.shape_a), self.shape_loops(state.shape_b), state.boundary_t)
        edits = state.edits or [LoopEdit() for _ in blend]
        return [lp if e.is_identity() else edit_loop(lp, e) for lp, e in zip(blend, edits)]

    def _current(self, state):
        s = state.code_t
        code = (1 - s) * self.code(state.shape_a) + s * self.code(state.shape_b)
        loops = self.blended_loops(state)
        one, seg, lps = fixed_shape(self.field, code, [torch.from_numpy(lp) for lp in loops])
        return one, seg, torch.cat(lps), loops


def open_view(ckpt: str | Path) -> CurrentView:
    """The view of a checkpoint (its network and data rebuilt from the config saved in it); the project's
    one-line errors for a missing, corrupt or foreign file and for a planar (2-D) run."""
    import hydra

    ckpt = Path(ckpt)
    field, cfg = load_field(ckpt)
    app = applications.of_config(cfg)
    if app is None:
        target = cfg.data.get("_target_", "?") if cfg.get("data") is not None else "?"
        raise CheckpointError(f"{ckpt}: a run of datamodule {target}, which the viewer does not know")
    if app.view is None:
        raise ConfigError(f"{ckpt}: a {app.name} run, which the viewer does not show (the viewer shows 3-D currents; "
                          "a planar run's figure: python src/figures.py fig1)")
    try:
        datamodule = hydra.utils.instantiate(cfg.data)
    except Exception as e:  # noqa: BLE001 - the data a checkpoint names may be gone
        err = user_error_in(e)
        raise CheckpointError(f"{ckpt}: its data cannot be loaded here ({err or type(e).__name__})") from None
    field.requires_grad_(False)
    if app.view == "shape_space":
        return ShapeSpaceView(ckpt, field, cfg, datamodule)
    return SingleCurrentView(ckpt, field, cfg, datamodule, app.name)
