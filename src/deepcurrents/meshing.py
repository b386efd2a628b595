"""Mesh extraction of a learned current (§5.2): marching cubes of f at s = mean f over Γ, pruned by |ω|.

The level set f⁻¹(s) is generically a closed surface that contains the represented surface Σ*; the paper
keeps the part where |∇f + α| ≥ δ. Faces are cut along |ω| = δ (and along Γ, below) by linear
interpolation rather than dropped whole, so the mesh boundary does not retreat by up to a grid cell. Near the wire α ~ 2·scale/r is too singular for the network to
cancel, so that rule alone keeps a rim of the level set *outside* Γ (measured in shared/FINDINGS.md: about
0.05 wide on the disk). Since Γ is known exactly we also trim the pieces of the level set that leave the curve
on its outer side (`trim_outside_boundary`, on by default; off reproduces the paper's rule; `outer_rim`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import trimesh
from skimage.measure import marching_cubes

from deepcurrents.config.mesh import DEFAULT_MESH
from deepcurrents.current import current_in_chunks, point_field
from deepcurrents.errors import DeepCurrentsError
from deepcurrents.geometry.biot_savart import biot_savart
from deepcurrents.geometry.clip import clip_mesh
from deepcurrents.geometry.polyline_distance import closest_point_on_segments
from deepcurrents.utils.memory import estimate_grid_bytes, require_memory

# Points per forward pass when evaluating f on a grid: bounds memory at about chunk × (RFF width) floats.
DEFAULT_CHUNK = 32768
# Vertices closer to Γ than this are tested for lying outside the curve (trimming); farther ones are not.
DEFAULT_TRIM_RADIUS = 0.1
# A piece of the level set that leaves Γ has a marching-cubes vertex within a grid cell of the curve (measured:
# the five rims of a torso come within 0.07-0.18 cells, the patches its chest lays beside them 1.8 cells or more).
TRIM_TOUCH_CELLS = 1.0


class MeshingError(DeepCurrentsError, RuntimeError):
    """Mesh extraction could not produce a surface (e.g. the level lies outside the range of f)."""


@dataclass
class ExtractedSurface:
    """The extracted open surface and what it was cut from.

    mesh: the pruned surface. level: s. omega_norm: |ω| at the pruned mesh's vertices. cell: the spacing of the
    grid marching cubes ran on (the finest, with `adaptive`).
    removed: with `keep_removed`, the rest of the level set (trimmed outside Γ, then pruned at |ω| < δ or the
    relative threshold), cut along the same curves, so that mesh and removed together are the level set; else None.
    """

    mesh: trimesh.Trimesh
    level: float
    omega_norm: np.ndarray
    level_set_faces: int
    cell: float
    removed: trimesh.Trimesh | None = None


@torch.no_grad()
def evaluate_on_grid(fn, resolution: int, lo: float = -1.0, hi: float = 1.0, chunk: int = DEFAULT_CHUNK,
                     device: torch.device | str = "cpu") -> np.ndarray:
    """fn on a resolution³ grid of [lo, hi]³ (corners included), in chunks. fn: (n, 3) → (n,)."""
    axis = torch.linspace(lo, hi, resolution, device=device)
    out = np.empty(resolution**3, dtype=np.float32)
    yz = torch.stack(torch.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 2)
    rows_per_chunk = max(1, chunk // yz.shape[0])
    for i0 in range(0, resolution, rows_per_chunk):
        xs = axis[i0 : i0 + rows_per_chunk]
        pts = torch.cat([xs.repeat_interleave(yz.shape[0])[:, None], yz.repeat(len(xs), 1)], 1)
        vals = torch.cat([fn(p) for p in pts.split(chunk)])
        out[i0 * yz.shape[0] : (i0 + len(xs)) * yz.shape[0]] = vals.float().cpu().numpy()
    return out.reshape(resolution, resolution, resolution)


# Adaptive extraction: f is first evaluated on a grid this many times coarser, and at full resolution only in
# the coarse cells where f crosses the level, dilated by this many coarse cells (a sheet between two coarse
# vertices is found by the sign change; the dilation covers a level set that bends within a cell). A part
# thinner than about one coarse cell that holds no coarse vertex can be missed (and capped where the band ends):
# with 2, at 256³ over the reconstruction box that is 0.009, a third of a finger's width.
ADAPTIVE_COARSENING = 2
ADAPTIVE_DILATION = 1


def adaptive_resolution(resolution: int, coarsening: int = ADAPTIVE_COARSENING) -> int:
    """The fine resolution an adaptive extraction uses for `resolution`: the next r ≥ resolution with
    (r − 1) divisible by the coarsening, so that every coarse vertex is a fine vertex."""
    return coarsening * math.ceil((resolution - 1) / coarsening) + 1


def grid_spacing(bounds: tuple[float, float], resolution: int, adaptive: bool = False) -> float:
    """The spacing of the grid marching cubes runs on for `resolution` over `bounds`³ (the fine grid's, with
    `adaptive`)."""
    lo, hi = bounds
    return (hi - lo) / ((adaptive_resolution(resolution) if adaptive else resolution) - 1)


@torch.no_grad()
def evaluate_near_level(fn, resolution: int, level: float, lo: float = -1.0, hi: float = 1.0,
                        chunk: int = DEFAULT_CHUNK, device: torch.device | str = "cpu",
                        coarsening: int = ADAPTIVE_COARSENING, dilation: int = ADAPTIVE_DILATION) -> np.ndarray:
    """fn on a resolution³ grid of [lo, hi]³, exact near the level set f = level and interpolated elsewhere.

    f is evaluated on the coarse grid of every `coarsening`-th vertex; coarse cells whose corners straddle
    `level` (dilated by `dilation` cells) are evaluated at every fine vertex; the other fine vertices take the
    trilinear interpolation of the coarse values, which stays on one side of the level in a cell whose corners
    all do, so marching cubes finds no surface there. `resolution` − 1 must be divisible by `coarsening`
    (`adaptive_resolution`). Returns (resolution,)³ float32, like `evaluate_on_grid`.
    """
    if (resolution - 1) % coarsening:
        raise ValueError(f"resolution {resolution}: resolution - 1 must be divisible by {coarsening}")
    rc = (resolution - 1) // coarsening + 1
    coarse = evaluate_on_grid(fn, rc, lo, hi, chunk, device)
    above = coarse > level
    corners = np.stack([above[i : rc - 1 + i, j : rc - 1 + j, k : rc - 1 + k]
                        for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    active = corners.any(0) & ~corners.all(0)  # (rc−1)³ cells crossed by the level set
    if dilation:
        from scipy.ndimage import binary_dilation

        active = binary_dilation(active, iterations=dilation)
    fine = torch.nn.functional.interpolate(torch.from_numpy(coarse)[None, None], size=(resolution,) * 3,
                                           mode="trilinear", align_corners=True)[0, 0].numpy()
    # fine vertices of the active cells: each active coarse cell covers (coarsening + 1)³ fine vertices
    mask = np.zeros((resolution,) * 3, dtype=bool)
    for ci, cj, ck in np.argwhere(active):
        i, j, k = ci * coarsening, cj * coarsening, ck * coarsening
        mask[i : i + coarsening + 1, j : j + coarsening + 1, k : k + coarsening + 1] = True
    idx = np.argwhere(mask)
    if len(idx):
        axis = torch.linspace(lo, hi, resolution, device=device)  # the same coordinates as the dense grid
        pts = axis[torch.as_tensor(idx, device=device)]
        vals = torch.cat([fn(p) for p in pts.split(chunk)])
        fine[mask] = vals.float().cpu().numpy()
    return fine


def current_at(field, x, segments, condition, chunk):
    """f, ∇f and ω at x (n, 3) of the current with boundary `segments`, in chunks without a training graph."""
    cs = current_in_chunks(field, x, lambda xc: biot_savart(xc, segments), condition, chunk)
    return cs.f, cs.grad_f, cs.omega


def side_of_boundary(vertices: torch.Tensor, normals: torch.Tensor, segments: torch.Tensor
                     ) -> tuple[torch.Tensor, torch.Tensor]:
    """Which side of Γ each vertex lies on: (side, distance to Γ), side < 0 on the *outer* side of the curve.

    With t̂ the tangent of the closest segment, q the closest point and n the level set's normal ∇f/|∇f|,
    the surface bounded by Γ leaves the curve along t̂ × n (right-hand rule with α's orientation; checked on
    the disk in the tests), so side = (p − q)·(t̂ × n) < 0 marks the rim beyond Γ. A half-plane test: it is
    only meaningful close to the curve. Shapes: vertices, normals (V, 3); segments (S, 2, 3) → (V,), (V,).
    """
    dist, q, j = closest_point_on_segments(vertices, segments)
    seg = segments.to(vertices.dtype)[j]
    t = seg[:, 1] - seg[:, 0]
    t = t / t.norm(dim=-1, keepdim=True).clamp_min(1e-30)
    inward = torch.linalg.cross(t, normals, dim=-1)
    return ((vertices - q) * inward).sum(-1), dist


def outer_rim(side: np.ndarray, dist: np.ndarray, faces: np.ndarray, radius: float, touch: float) -> np.ndarray:
    """The trimming field: < 0 on the pieces of the level set that leave Γ on its outer side, ≥ 0 elsewhere.

    A vertex is marked when it is within `radius` of Γ and on the outer side (`side_of_boundary`). Where the
    surface passes near the curve without leaving it (a torso's chest and armpit beside a shoulder opening,
    another sheet of a knotted surface), the half-plane test marks patches of the surface itself; the rim
    beyond Γ starts *at* the curve. So only connected pieces of marked vertices (joined by mesh edges) that
    come within `touch` of Γ keep their side; the others get +radius, as does every vertex farther than `radius`.
    Shapes: side, dist (V,); faces (F, 3) → (V,).
    """
    near = dist < radius
    out = np.where(near, side, radius)  # the true side near Γ, so that clipping cuts along side = 0
    marked = near & (side < 0)
    if not marked.any():
        return out
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    piece = trimesh.graph.connected_component_labels(edges[marked[edges].all(1)], node_count=len(side))
    closest = np.full(piece.max() + 1, np.inf)
    np.minimum.at(closest, piece[marked], dist[marked])
    out[marked & (closest[piece] > touch)] = radius
    return out


def faint_components(faces: np.ndarray, omega_norm: np.ndarray, relative: float) -> np.ndarray:
    """Vertices (V,) bool of the connected pieces of a mesh (faces (F, 3) into V vertices) whose median |ω|
    (omega_norm (V,)) is below `relative` × the median over all vertices: crossings of the level without the
    sheet's jump. Vertices used by no face are never faint."""
    from scipy.ndimage import median
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(omega_norm)
    rows, cols = faces.ravel(), faces[:, [1, 2, 0]].ravel()  # each face's three edges
    _, label = connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)), directed=False)
    used = np.zeros(n, bool)
    used[rows] = True
    threshold = relative * float(np.median(omega_norm[used]))
    pieces = np.unique(label[used])
    faint_label = pieces[np.asarray(median(omega_norm, label, pieces)) < threshold]  # one pass, not one per piece
    return used & np.isin(label, faint_label)


# Beyond this many σ from Γ the blended level's shift (a Gaussian) is below 1e-4 of f − s on Γ: not computed.
BLEND_CUTOFF_SIGMAS = 4.3


def blend_terms(x: torch.Tensor, segments: torch.Tensor, on_curve: torch.Tensor, sigma: float
                ) -> tuple[torch.Tensor, torch.Tensor]:
    """The blend's weight w = exp(−d(x)²/2σ²) and the curve's value v(c(x)) at points x (n, 3): c(x) the closest
    point of Γ's segments (S, 2, 3), d(x) the distance to it, v interpolated linearly along the segment from
    `on_curve` (2S,) (its values at the segments' starts, then at their ends). Both zero beyond
    BLEND_CUTOFF_SIGMAS·σ of Γ's bounding box. → (w (n,), v (n,))."""
    weight = torch.zeros(len(x), dtype=x.dtype, device=x.device)
    value = torch.zeros_like(weight)
    reach = BLEND_CUTOFF_SIGMAS * sigma
    flat = segments.reshape(-1, 3)
    near = ((x >= flat.min(0).values - reach) & (x <= flat.max(0).values + reach)).all(-1)
    if not near.any():
        return weight, value
    dist, point, k = closest_point_on_segments(x[near], segments)
    a, b = segments[k, 0], segments[k, 1]
    t = ((point - a).norm(dim=-1) / (b - a).norm(dim=-1).clamp_min(1e-30)).clamp(0, 1)
    start, end = on_curve[: len(segments)], on_curve[len(segments):]
    value[near] = ((1 - t) * start[k] + t * end[k]).to(x.dtype)
    weight[near] = torch.exp(-0.5 * (dist / sigma) ** 2)
    return weight, value


def boundary_blended_shift(x: torch.Tensor, segments: torch.Tensor, on_curve: torch.Tensor, sigma: float
                           ) -> torch.Tensor:
    """(f(c(x)) − s)·exp(−d(x)²/2σ²) at points x (n, 3), with `on_curve` (2S,) = f − s at the segments' starts,
    then at their ends (`blend_terms`). (n,)."""
    weight, value = blend_terms(x, segments, on_curve, sigma)
    return value * weight


# Below this share of weight off Γ (1 − mean w over the level points) the blended field's mean fixes no level (on
# Γ it equals s for every s): the level stays mean f, as over the paper's boundary points.
MIN_OFF_CURVE_SHARE = 0.05


def blended_level(f_points: torch.Tensor, curve_weighted: torch.Tensor, weight: torch.Tensor, mean_f: float
                  ) -> float:
    """The level s whose blended field g = f − (f(c) − s)·w averages to s over the level points:
    s = (E f − E f(c)·w) / (1 − E w), from f there (P,), f(c)·w (P,) with c their closest points of Γ, and
    w = exp(−d²/2σ²) (P,). With s = E f the blended field's mean over the data is not s (near Γ it follows f along
    the curve), and the level set sits off the data on average by the curve's drift; this s restores the level
    rule's meaning. `mean_f` (E f) where the level points carry under MIN_OFF_CURVE_SHARE of their weight off Γ."""
    off = 1.0 - float(weight.mean())
    if off < MIN_OFF_CURVE_SHARE:
        return mean_f
    return (float(f_points.mean()) - float(curve_weighted.mean())) / off


def extract_surface(field, segments: torch.Tensor, resolution: int = DEFAULT_MESH.resolution,
                    bounds: tuple[float, float] = (-1, 1), prune_delta: float = DEFAULT_MESH.prune_delta,
                    trim_outside_boundary: bool = DEFAULT_MESH.trim_outside_boundary,
                    trim_radius: float = DEFAULT_TRIM_RADIUS, condition: torch.Tensor | None = None,
                    level_points: torch.Tensor | None = None, chunk: int = DEFAULT_CHUNK,
                    adaptive: bool = DEFAULT_MESH.adaptive, keep_removed: bool = False,
                    prune_relative: float = DEFAULT_MESH.prune_relative,
                    level_blend_radius: float = DEFAULT_MESH.level_blend_radius) -> ExtractedSurface:
    """Mesh the surface a current ∇f + α_Γ represents.

    Args:
        field: f_θ, callable (x (n,3) or (1,n,3), condition) → f.
        segments: (S, 2, 3) segments of Γ.
        resolution: marching-cubes grid size per axis over `bounds`³.
        prune_delta: δ; vertices with |ω| < δ are removed (0 keeps the whole level set).
        condition: (1, C) code for conditioned fields (shape spaces), else None.
        level_points: (P, 3) points where f is averaged for the level s (default: the segments' start points,
            i.e. mean f over Γ as in the paper; `MeshSettings.level` = "surface" passes samples of the target).
        adaptive: evaluate f at full resolution only near the level set (`evaluate_near_level`; the
            resolution is rounded up by `adaptive_resolution`): 256³ costs about 1.5× what 128³ costs densely;
            parts thinner than about two fine cells' worth of coarse grid may be missed (see ADAPTIVE_COARSENING).
        keep_removed: also return the trimmed and pruned parts of the level set (`ExtractedSurface.removed`).
        prune_relative: ρ; also remove each connected piece of the level set whose median |ω| is below ρ ×
            the median over the whole level set (`faint_components`): where f crosses s without its jump (a
            residue of ∇f ≠ −α inside a closed part, say) |ω| is a fraction of a sheet's. Whole pieces, so a
            weak spot inside the sheet is not punched out (a departure from the paper's absolute δ, used by the
            reconstruction presets; 0: δ only).
        level_blend_radius: σ > 0 lets the level follow f along Γ near the curve: the level set is that of
            f(x) − (f(c(x)) − s)·exp(−d(x)²/2σ²) at s, with c(x) the closest point of Γ and d(x) the distance to
            it (`boundary_blended_shift`). Where f is mid-jump drifts along Σ (on a head, about half the unit
            jump below s within 0.05 of the neck loop), one level leaves the sheet near Γ and folds inside; this
            level passes through Γ and is s away from it, with s chosen so that the blended field's mean over the
            level points is s (`blended_level`). 0: one level s.
    Returns:
        `ExtractedSurface`; raises `MeshingError` when f has no level set at s inside the box.
    """
    param = next(field.parameters())
    device, dtype = param.device, param.dtype
    segments = segments.to(device=device, dtype=dtype)

    fn = point_field(field, condition)

    def f_value(p):
        return fn(p.to(dtype), condition)

    f_only = f_value

    def current(p):
        return current_at(field, p, segments, condition, chunk)

    if adaptive:
        resolution = adaptive_resolution(resolution)
    require_memory(estimate_grid_bytes(resolution), f"marching cubes at resolution {resolution}³",
                   "lower mesh.resolution")
    at = segments[:, 0] if level_points is None else level_points.to(device, dtype)
    with torch.no_grad():
        f_at = f_only(at)
        level = float(f_at.mean())
        if level_blend_radius > 0:
            f_ends = f_value(torch.cat([segments[:, 0], segments[:, 1]]))  # f on Γ at the segments' ends
            weight, curve = blend_terms(at, segments, f_ends, level_blend_radius)  # w and f(c) at the level points
            level = blended_level(f_at, curve * weight, weight, level)
            on_curve = f_ends - level  # f − s at both ends

            def f_only(p):
                return f_value(p) - boundary_blended_shift(p.to(dtype), segments, on_curve, level_blend_radius)
    lo, hi = bounds
    if adaptive:
        grid = evaluate_near_level(f_only, resolution, level, lo, hi, chunk, device)
    else:
        grid = evaluate_on_grid(f_only, resolution, lo, hi, chunk, device)
    if not (grid.min() < level < grid.max()):
        raise MeshingError(f"the level s = {level:.4g} (mean f over its points) is outside the range of f on the grid "
                           f"[{grid.min():.4g}, {grid.max():.4g}]: the current has no surface here")
    spacing = grid_spacing(bounds, resolution)  # resolution is the fine one already, with adaptive
    verts, faces, _, _ = marching_cubes(grid, level, spacing=(spacing,) * 3)
    verts = verts + lo
    n_level_set_faces = len(faces)
    v = torch.as_tensor(verts, dtype=dtype, device=device)
    _, grad_f, omega = current(v)
    omega_norm = omega.norm(dim=-1)
    omega_np = omega_norm.cpu().numpy().astype(np.float64)
    removed = []  # (vertices, faces) of each cut-away part, with keep_removed

    def cut(verts, faces, keep, omega_np):
        if keep_removed:
            removed.append(clip_mesh(verts, faces, -keep)[:2])
        return clip_mesh(verts, faces, keep, (omega_np,))

    if trim_outside_boundary:
        normals = grad_f / grad_f.norm(dim=-1, keepdim=True).clamp_min(1e-30)
        side, dist = (a.cpu().numpy() for a in side_of_boundary(v, normals, segments))
        rim = outer_rim(side, dist, faces, trim_radius, TRIM_TOUCH_CELLS * spacing)
        verts, faces, (omega_np,) = cut(verts, faces, rim, omega_np)
    if prune_delta > 0:
        verts, faces, (omega_np,) = cut(verts, faces, omega_np - prune_delta, omega_np)
    if prune_relative > 0 and len(faces):
        faint = faint_components(faces, omega_np, prune_relative)
        if faint.any():
            verts, faces, (omega_np,) = cut(verts, faces, np.where(faint, -1.0, 1.0), omega_np)
    mesh = trimesh.Trimesh(verts, faces, process=False)
    rest = None
    if keep_removed:
        offsets = np.cumsum([0] + [len(rv) for rv, _ in removed])
        rest = trimesh.Trimesh(np.concatenate([rv for rv, _ in removed]) if removed else np.zeros((0, 3)),
                               np.concatenate([rf + o for (_, rf), o in zip(removed, offsets)]) if removed
                               else np.zeros((0, 3), np.int64), process=False)
    return ExtractedSurface(mesh, level, omega_np, n_level_set_faces, spacing, rest)
