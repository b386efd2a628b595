"""A user's own triangle mesh brought into a shape-space category's frame, so that its identity code can be fitted.

Any topology and vertex count: the mesh only has to be a manifold open surface with as many boundary loops as
the category's meshes. The steps:

1. read and check it (one `UserMeshError` line each: unreadable, non-manifold edges, no boundary, another loop
   count);
2. a similarity x ↦ s·R(x − c) + o onto the category's mean training mesh (the meshes of a prepared category
   share their connectivity, so the mean of their vertices is a mesh): s matches the surface areas (an area
   barely changes with pose, unlike ICP's own scale estimate), and R, c, o are the best of the four proper sign
   choices of the principal axes after rigid ICP (surface samples → closest points of the mean mesh, Kabsch,
   `ICP_ITERATIONS` times);
3. faces flipped if the aligned normals disagree with the mean mesh's (the category's loops run with the surface
   on the left), loops put in the category's order (matching loop centroids) and each resampled at the arc-length
   positions of the mean loop's vertices, starting at the point nearest its first vertex, for the boundary
   encoders. The mesh's own border stays the Γ of the fit (α, metric, surface loss).

The result is an item like a prepared one (vertices, faces, loops) plus ``encoder_loops``, and the similarity,
so that distances can be reported in the user's units (divide by s).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from deepcurrents.data.reconstruction import ReconstructionDataError, oriented_loops, read_target_mesh
from deepcurrents.errors import DeepCurrentsError
from deepcurrents.geometry.loops import arc_length_fractions
from deepcurrents.geometry.mesh_ops import closest_points_on_mesh, face_areas, manifold_problem
from deepcurrents.geometry.rigid import kabsch_rotation
from deepcurrents.mesh_comparison import face_normals, sample_surface

# Rigid ICP iterations per sign candidate of the principal axes: the mean distance settles within ~20 on the
# remeshed and re-posed hands of tests/test_user_mesh.py.
ICP_ITERATIONS = 30
# Surface samples of the user's mesh per ICP iteration.
ICP_SAMPLES = 4000


class UserMeshError(DeepCurrentsError, ValueError):
    """A mesh that cannot be fitted in this category (named in one line)."""


@dataclass
class Similarity:
    """x ↦ scale · (x − centre) @ rotation.T + offset (user units → the category's frame)."""

    scale: float
    rotation: np.ndarray  # (3, 3), det +1
    centre: np.ndarray  # (3,)
    offset: np.ndarray  # (3,)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.scale * (np.asarray(x, np.float64) - self.centre) @ self.rotation.T + self.offset


def check_manifold_open(v: np.ndarray, f: np.ndarray, name: str, n_loops: int, category: str) -> list[np.ndarray]:
    """The border loops of (V, 3), (F, 3) (surface on the left), or a `UserMeshError` naming what is wrong."""

    problem = manifold_problem(f)
    if problem:
        raise UserMeshError(f"{name}: {problem}")
    loops = oriented_loops(f)
    if not loops:
        raise UserMeshError(f"{name}: the mesh is closed (no boundary loop); a {category} mesh has {n_loops}")
    if len(loops) != n_loops:
        raise UserMeshError(f"{name}: the mesh has {len(loops)} boundary loops but every {category} mesh has "
                            f"{n_loops} (fill holes or cut openings to match)")
    return loops


def _area_centroid_and_area(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, float]:
    a = face_areas(v, f, dtype=None)
    return (a[:, None] * v[f].mean(1)).sum(0) / a.sum(), float(a.sum())


def _principal_axes(x: np.ndarray) -> np.ndarray:
    """Rows: the principal directions of points x (n, 3), largest variance first."""
    _, _, vt = np.linalg.svd(x - x.mean(0), full_matrices=False)
    return vt


def align_to(v: np.ndarray, f: np.ndarray, ref_v: np.ndarray, ref_f: np.ndarray, scale: float | None = None,
             seed: int = 0) -> tuple[Similarity, float]:
    """The similarity taking mesh (v, f) onto mesh (ref_v, ref_f) (module docstring, step 2) and its mean
    sample-to-reference distance after alignment (in the reference's units). scale: the factor from the
    mesh's units to the reference's, if known (else the two areas are matched)."""

    c, area = _area_centroid_and_area(v, f)
    rc, ref_area = _area_centroid_and_area(ref_v, ref_f)
    if scale is None:  # areas barely change with pose; ICP's own scale estimate drifts with it
        scale = float(np.sqrt(ref_area / area))
    y, _ = sample_surface(v, f, ICP_SAMPLES, seed)
    ry, _ = sample_surface(ref_v, ref_f, ICP_SAMPLES, seed)
    axes, ref_axes = _principal_axes(y), _principal_axes(ry)
    best = None
    for signs in itertools.product((1.0, -1.0), repeat=3):
        r = ref_axes.T @ np.diag(signs) @ axes
        if np.linalg.det(r) < 0:
            continue
        sim = Similarity(scale, r, c, rc)
        for _ in range(ICP_ITERATIONS):  # closest points, then the rotation and shift fitting them (Kabsch)
            _, _, q = closest_points_on_mesh(sim(y), ref_v, ref_f)
            r = kabsch_rotation(y - y.mean(0), q - q.mean(0))
            sim = Similarity(scale, r, y.mean(0), q.mean(0))
        err = float(np.sqrt(np.maximum(closest_points_on_mesh(sim(y), ref_v, ref_f)[0], 0)).mean())
        if best is None or err < best[1]:
            best = (sim, err)
    return best


def resample_loop(points: np.ndarray, fractions: np.ndarray, start_near: np.ndarray) -> np.ndarray:
    """A closed polyline (m, 3) resampled at the arc-length `fractions` (n,) in [0, 1) of its length, from the
    point of the polyline nearest `start_near` (3,), in the polyline's direction. (n, 3).

    With the fractions of the category's mean loop (`arc_length_fractions`), the boundary encoders see the
    spacing of vertices they were trained on; a loop equal to the mean loop comes back vertex for vertex."""
    closed = np.vstack([points, points[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    d = closed[1:] - closed[:-1]  # the nearest point of the polyline to start_near, as an arc-length position
    t = np.clip(((start_near - closed[:-1]) * d).sum(1) / np.maximum((d * d).sum(1), 1e-30), 0, 1)
    k = int(np.argmin(np.linalg.norm(closed[:-1] + t[:, None] * d - start_near, axis=1)))
    targets = (s[k] + t[k] * seg[k] + total * np.asarray(fractions)) % total
    idx = np.clip(np.searchsorted(s, targets, side="right") - 1, 0, len(seg) - 1)
    frac = (targets - s[idx]) / np.maximum(seg[idx], 1e-30)
    return closed[idx] + frac[:, None] * (closed[idx + 1] - closed[idx])


def prepare_user_mesh(path: str | Path, category, num_reference: int, units_to_source: float | None = None,
                      seed: int = 0) -> tuple[dict, Similarity, float]:
    """(item, similarity, alignment error) of a user's mesh file for a `PreparedCategory` whose first
    `num_reference` meshes (the training shapes) give the mean mesh.

    units_to_source: the factor from the file's units to the category's source units (metres for Anny; e.g.
    0.001 for a scan in millimetres); the category's own scale is then applied, so the mesh keeps its size
    relative to the training meshes. None: its area is matched to the mean mesh's (its size is not kept).
    """

    path = Path(path)
    if path.is_dir():
        raise UserMeshError(f"mesh {path}: a folder; give a mesh file (.ply, .obj, .off, .stl)")
    if not path.is_file():
        raise UserMeshError(f"mesh {path}: no such file")
    try:
        v, f = read_target_mesh(path)
    except ReconstructionDataError as e:
        raise UserMeshError(str(e).replace("target mesh", "mesh", 1)) from None
    name = path.name
    loops = check_manifold_open(v, f, name, category.n_loops, category.category)
    ref = [category[i] for i in range(num_reference)]
    ref_v = torch.stack([it["vertices"] for it in ref]).double().mean(0).numpy()
    ref_f = ref[0]["faces"].numpy()
    scale = None if units_to_source is None else float(units_to_source) * float(category.manifest["scale"])
    if scale is not None and not (np.isfinite(scale) and scale > 0):
        raise UserMeshError(f"units_to_source={units_to_source}: must be a positive number")
    sim, err = align_to(v, f, ref_v, ref_f, scale, seed)
    av = sim(v)
    # orientation: the aligned normals against the mean mesh's at the closest points
    tri = av[f].mean(1)
    _, face, _ = closest_points_on_mesh(tri, ref_v, ref_f)
    if float((face_normals(av, f) * face_normals(ref_v, ref_f)[face]).sum(1).mean()) < 0:
        f = f[:, ::-1].copy()
        loops = oriented_loops(f)
    ref_loops = [ref_v[lp.numpy()] for lp in ref[0]["loops"]]
    centres = [av[lp].mean(0) for lp in loops]
    order = min(itertools.permutations(range(len(loops))),
                key=lambda p: sum(np.linalg.norm(centres[j] - r.mean(0)) for j, r in zip(p, ref_loops)))
    loops = [loops[j] for j in order]
    encoder_loops = [torch.from_numpy(resample_loop(av[lp], arc_length_fractions(r), r[0])).float()
                     for lp, r in zip(loops, ref_loops)]
    item = {"name": path.stem, "vertices": torch.from_numpy(av).float(), "faces": torch.from_numpy(f.copy()).long(),
            "loops": [torch.from_numpy(lp.copy()).long() for lp in loops], "encoder_loops": encoder_loops}
    if float(np.abs(av).max()) > 0.6:
        raise UserMeshError(f"{name}: after alignment the mesh reaches |x|∞ = {float(np.abs(av).max()):.3f} > 0.6, "
                            f"outside the {category.category} box (is it a {category.category} mesh? alignment error {err:.3f})")
    return item, sim, err
