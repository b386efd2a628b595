"""Measures of a shape space beyond the per-shape Chamfer: how sharp a decoded current is, and how much of the
identity difference between two training shapes their codes carry.

**Sharpness** of one decoded current ω (a training shape or an interpolated cell) against its extracted mesh Σ*:
    mass_area            = ∫_U |ω| dx / (4π·scale)        (`deepcurrents.current.mass_to_area`)
    mass_to_mesh_area    = mass_area / area(Σ*)            ≈ 1 for a sharp sheet, larger where mass is spread
    mass_near_mesh_share = ∫_{d(x, Σ*) < r} |ω| / ∫_U |ω|  ≈ 1 for a sharp sheet, smaller for fuzz

The integrals are split where the mass lives. The band B = {d(x, Σ*) < r} is sampled through the mesh:
points y + t·n(y) with y area-uniform on Σ* and t uniform in (−r, r), each standing for 2r·area(Σ*)/n of volume
(exact for a flat sheet; the curvature term is O(r/R) for curvature radius R ≫ r). The rest of U is sampled by
scrambled Sobol points, keeping those farther than r from Σ*. A uniform draw alone would put a handful of its
points in the band where a sharp current has nearly all its mass.

**Fragments** of the extracted mesh Σ* (faces joined through shared edges):
    stray_area_share = 1 − area(largest component) / area(Σ*)   0 for one connected sheet, > 0 for loose pieces

A decoded shape of a category with one connected surface (a hand, a head, a torso) should be one component;
loose pieces floating off it are what the two current-based measures above reward when they shrink the mesh.

**Code usage** of two training shapes a, b at a fixed boundary Γ:
    usage = Chamfer(decode(z_a, Γ), decode(z_b, Γ)) / Chamfer(M_a, M_b)

(symmetric Chamfer). 1: the codes carry all the identity difference of the two meshes; 0: the decoder ignores
them and the shape follows Γ alone. Γ = Γ_a and Γ = Γ_b are both used and the two ratios averaged.

**Lookup baseline** of a held-out mesh M with loops Γ: what a perfect lookup table of the training meshes M_j
would give it, each moved by the rigid motion T_j that best takes its loops onto Γ (Kabsch on corresponding loop
vertices, as ``model.frame=loops`` reads a shape in its loops' frame):
    lookup = min_j E_{y∼U(M)} dist(y, T_j M_j)        (Σ→Σ*, as the held-out fits are measured)

A fitted code whose shape is farther from M than this has not generalised beyond its training meshes.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from deepcurrents.config.evaluation import DEFAULT_SHARPNESS_RADIUS, DEFAULT_SHARPNESS_SAMPLES
from deepcurrents.current import field_device_dtype, mass_to_area
from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE
from deepcurrents.geometry.mesh_ops import closest_points_on_mesh, face_areas, face_components
from deepcurrents.geometry.rigid import kabsch_rotation
from deepcurrents.mesh_comparison import compare_meshes, face_normals, mesh_area, sample_surface
from deepcurrents.meshing import current_at

# Points per mesh for the Chamfer distances of code usage.
DEFAULT_USAGE_SAMPLES = 20_000
# Points on a held-out mesh for its distance to each training mesh of the lookup baseline (as many as a fit's
# Chamfer is measured with, eval.samples in the presets).
DEFAULT_LOOKUP_SAMPLES = 20_000
# Two training meshes closer than this (symmetric Chamfer) coincide: closest-point rounding is ~1e-16, and a
# ratio to it would be noise.
COINCIDENT_CHAMFER = 1e-9


def sharpness(omega_fn, vertices: np.ndarray, faces: np.ndarray, domain=(-1.0, 1.0),
              radius: float = DEFAULT_SHARPNESS_RADIUS, n: int = DEFAULT_SHARPNESS_SAMPLES, seed: int = 0,
              scale: float = BIOT_SAVART_SCALE) -> dict:
    """The sharpness measures of the module docstring for the current `omega_fn` against mesh (V, 3), (F, 3).

    Args:
        omega_fn: x (n, 3) float64 → ω(x) (n, 3) (any float dtype; no graph is needed).
        domain: (lo, hi), U = [lo, hi]³. radius: r. n: points of the band and points of the rest of U, each.
    Returns mass_area, mesh_area, mass_to_mesh_area, mass_near_mesh_share (NaN ratios for an empty mesh).
    """
    if radius <= 0 or n < 1:
        raise ValueError(f"sharpness needs radius > 0 and n >= 1, got radius={radius}, n={n}")
    v, f = np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    lo, hi = domain
    area = mesh_area(v, f)
    sobol = torch.quasirandom.SobolEngine(3, scramble=True, seed=seed)
    x = (lo + (hi - lo) * sobol.draw(n, dtype=torch.float64)).numpy()
    if area > 0:
        far = np.sqrt(np.maximum(closest_points_on_mesh(x, v, f)[0], 0)) >= radius
    else:
        far = np.ones(len(x), bool)
    density = _norm(omega_fn, x)
    far_mass = (hi - lo) ** 3 * float((density * far).sum()) / n
    near_mass = 0.0
    if area > 0:
        y, face = sample_surface(v, f, n, seed)
        t = radius * (2 * torch.quasirandom.SobolEngine(1, scramble=True, seed=seed + 1).draw(n, dtype=torch.float64)
                      .numpy()[:, 0] - 1)
        band = y + t[:, None] * face_normals(v, f)[face]
        near_mass = 2 * radius * area * float(_norm(omega_fn, band).mean())
    total = near_mass + far_mass
    m_area = mass_to_area(total / (hi - lo) ** 3, (hi - lo) ** 3, scale)
    return {"mass_area": m_area, "mesh_area": area,
            "mass_to_mesh_area": m_area / area if area > 0 else math.nan,
            "mass_near_mesh_share": near_mass / total if area > 0 and total > 0 else math.nan}


def fragments(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """Components (edge-connected) of mesh (V, 3), (F, 3) and the area share outside the largest one.

    Returns components (int) and stray_area_share (0 for a single component; NaN for an empty mesh).
    """
    f = np.asarray(faces, np.int64)
    area = face_areas(np.asarray(vertices, np.float64), f) if len(f) else np.zeros(0)
    if len(f) == 0 or area.sum() <= 0:
        return {"components": 0, "stray_area_share": math.nan}
    per_component = np.bincount(face_components(f), weights=area)
    return {"components": len(per_component),
            "stray_area_share": float(1.0 - per_component.max() / per_component.sum())}


def _norm(omega_fn, x: np.ndarray) -> np.ndarray:
    """|ω| at x (n, 3) as float64 (n,)."""
    with torch.no_grad():
        w = omega_fn(torch.from_numpy(x))
    return w.double().norm(dim=-1).cpu().numpy()


def field_omega(field, segments: torch.Tensor, chunk: int = 16384):
    """ω = ∇f + α of a single-surface field (e.g. `FixedCondition`) as the `omega_fn` of `sharpness`."""

    _, dtype = field_device_dtype(field)

    def omega(x: torch.Tensor) -> torch.Tensor:
        return current_at(field, x.to(dtype), segments.to(dtype), None, chunk)[2]

    return omega


def code_usage(decoded_a: tuple, decoded_b: tuple, mesh_a: tuple, mesh_b: tuple,
               n_samples: int = DEFAULT_USAGE_SAMPLES, seed: int = 0) -> dict:
    """The usage ratio of one fixed boundary: meshes are (vertices (V, 3), faces (F, 3)) pairs.

    decoded_a, decoded_b: the shapes decoded from codes a and b at the same Γ; mesh_a, mesh_b: the two training
    meshes. Returns decoded_chamfer, data_chamfer and code_usage (NaN if a decoded mesh is empty or the two
    meshes coincide).
    """
    if min(len(decoded_a[1]), len(decoded_b[1])) == 0:
        decoded = math.inf
    else:
        decoded = compare_meshes(*decoded_a, *decoded_b, n_samples, seed=seed)["chamfer_symmetric"]
    data = compare_meshes(*mesh_a, *mesh_b, n_samples, seed=seed)["chamfer_symmetric"]
    usage = decoded / data if data > COINCIDENT_CHAMFER and math.isfinite(decoded) else math.nan
    return {"decoded_chamfer": decoded, "data_chamfer": data, "code_usage": usage}


def lookup_baseline(target: tuple, target_loops: np.ndarray, training: list[tuple],
                    n_samples: int = DEFAULT_LOOKUP_SAMPLES, seed: int = 0) -> dict:
    """The lookup baseline of the module docstring for one held-out mesh.

    Args:
        target: (vertices (V, 3), faces (F, 3)); target_loops: its loops' vertices (n, 3), loops concatenated in
            order; training: [(vertices (V_j, 3), faces (F_j, 3), loop vertices (n, 3))], loops numbered alike.
        n_samples, seed: the target's area-uniform points (the same as `compare_meshes(…, seed=seed)` draws).
    Returns lookup_chamfer_target_to_recon and lookup_shape (the position in `training` of the nearest mesh).
    """
    tv, tf = np.asarray(target[0], np.float64), np.asarray(target[1], np.int64)
    q = np.asarray(target_loops, np.float64)
    if not training:
        raise ValueError("the lookup baseline needs at least one training mesh")
    y, _ = sample_surface(tv, tf, n_samples, seed)
    best, best_j = math.inf, -1
    for j, (v, f, loops) in enumerate(training):
        p = np.asarray(loops, np.float64)
        if p.shape != q.shape:
            raise ValueError(f"training mesh {j} has loops of {p.shape[0]} vertices, the target {q.shape[0]}: the "
                             "lookup baseline needs corresponding loops")
        r = kabsch_rotation(p - p.mean(0), q - q.mean(0))
        moved = (np.asarray(v, np.float64) - p.mean(0)) @ r.T + q.mean(0)
        d = float(np.sqrt(np.maximum(closest_points_on_mesh(y, moved, np.asarray(f, np.int64))[0], 0)).mean())
        if d < best:
            best, best_j = d, j
    return {"lookup_chamfer_target_to_recon": best, "lookup_shape": best_j}
