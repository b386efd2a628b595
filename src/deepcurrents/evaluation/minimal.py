"""Evaluation of a minimal surface (§5.1): mass-derived area, extracted mesh, distances to an exact surface."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch
import trimesh

from deepcurrents.config.mesh import (
    DEFAULT_MASS_SAMPLES,
    DEFAULT_MESH,
    MeshSettings,
)
from deepcurrents.current import current_in_chunks, field_device_dtype, mass_to_area
from deepcurrents.data.minimal import MinimalSurfaceData
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE, biot_savart
from deepcurrents.geometry.exact import exact_surface_for
from deepcurrents.meshing import extract_surface
from deepcurrents.render import render_surface
from deepcurrents.surface_rims import rim_caption, rim_metrics
from deepcurrents.utils.atomic import export_mesh_atomic, write_metrics_json
from deepcurrents.utils.modes import evaluates

# Points of each extracted mesh used for mean/max distance to an exact surface.
DISTANCE_SAMPLES = 100_000


def estimate_mean_density(field, alpha_fn, domain=(-1.0, 1.0), n: int = DEFAULT_MASS_SAMPLES,
                          chunk: int = 16384, seed: int = 0, condition=None) -> float:
    """E_{x∼U}|∇f(x) + α(x)| by scrambled Sobol quadrature (Euclidean metric).

    Args:
        field: f_θ, (x (n,3), condition) → (n,) (a conditioned field gets x as (1, n, 3)).
        alpha_fn: x (n, 3) → α♯(x) (n, 3), e.g. ``lambda x: biot_savart(x, segments)``.
    """
    device, dtype = field_device_dtype(field)
    lo, hi = domain
    sobol = torch.quasirandom.SobolEngine(3, scramble=True, seed=seed)
    total = 0.0
    for start in range(0, n, chunk):  # consecutive draws continue one sequence: the same points as one draw
        xc = (lo + (hi - lo) * sobol.draw(min(chunk, n - start), dtype=torch.float64)).to(device, dtype)
        total += float(current_in_chunks(field, xc, alpha_fn, condition, chunk).omega.double().norm(dim=-1).sum())
    return total / n


# A mesh border edge within this many grid cells of a wall of U lies on the wall (marching cubes puts a surface
# cut by the box at the outermost cell layer).
WALL_CELLS = 1.5
# More of the border than this share on the walls: the current ends on ∂U instead of spanning Γ (warned).
WALL_BORDER_WARNING = 0.05


def wall_contact(mesh, domain, resolution: int) -> dict:
    """How much of an extracted surface's border lies on the walls of U = [lo, hi]³ rather than on Γ.

    Returns reaches_domain_wall (1.0 / 0.0: a vertex within `WALL_CELLS` cells of a wall) and
    border_on_walls_fraction (length share of the border edges, edges of one face, with both ends that close)."""
    lo, hi = domain
    tol = WALL_CELLS * (hi - lo) / max(resolution - 1, 1)
    if len(mesh.faces) == 0:
        return {"reaches_domain_wall": 0.0, "border_on_walls_fraction": 0.0}
    v = np.asarray(mesh.vertices)
    near = (np.minimum(v - lo, hi - v) < tol).any(1)
    edges = np.sort(np.asarray(mesh.faces)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    border = uniq[counts == 1]
    length = np.linalg.norm(v[border[:, 0]] - v[border[:, 1]], axis=1)
    on_wall = near[border[:, 0]] & near[border[:, 1]]
    share = float(length[on_wall].sum() / length.sum()) if length.sum() > 0 else 0.0
    return {"reaches_domain_wall": float(near.any()), "border_on_walls_fraction": share}


def _sample_mesh(mesh, n: int, seed: int = 0) -> np.ndarray:
    if len(mesh.faces) == 0:
        return np.zeros((0, 3))
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(pts)


@evaluates("field")
def evaluate_surface(field, boundary, domain=(-1.0, 1.0), exact=None, out_dir: str | Path | None = None,
                     resolution: int = DEFAULT_MESH.resolution, prune_delta: float = DEFAULT_MESH.prune_delta,
                     trim_outside_boundary: bool = DEFAULT_MESH.trim_outside_boundary,
                     mass_samples: int = DEFAULT_MESH.mass_samples, title: str = "", scale: float = BIOT_SAVART_SCALE,
                     adaptive: bool = DEFAULT_MESH.adaptive,
                     level_blend_radius: float = DEFAULT_MESH.level_blend_radius) -> dict:
    """Metrics of a current with boundary `boundary`; writes mesh.ply, surface.png, metrics.json to out_dir.

    Returns a dict: mass_area (vol(U)·E|ω|/(4π·scale)), mesh_area, level_set_faces, mesh_faces, the rim check of
    every loop and the closed pieces (`deepcurrents.surface_rims`, with its ``surface_warnings`` lines), and with
    an exact surface: exact_area, mesh_area_rel_error, mass_area_rel_error, mean/max distance to it.
    """
    seg = boundary.segments()
    lo, hi = domain
    metrics: dict = {}
    if mass_samples:
        seg_d = seg.to(*field_device_dtype(field))
        e = estimate_mean_density(field, lambda x: biot_savart(x, seg_d), domain, mass_samples)
        metrics["mean_density"] = e
        metrics["mass_area"] = mass_to_area(e, (hi - lo) ** 3, scale)
    surf = extract_surface(field, seg, resolution, domain, prune_delta, trim_outside_boundary, adaptive=adaptive,
                           level_blend_radius=level_blend_radius)
    mesh = surf.mesh
    metrics.update(level=surf.level, level_set_faces=surf.level_set_faces, mesh_faces=len(mesh.faces),
                   mesh_area=float(mesh.area), **wall_contact(mesh, domain, resolution))
    metrics.update(rim_metrics(mesh.vertices, mesh.faces, [lp.numpy() for lp in boundary.loops], surf.cell,
                               f"the surface ({title})" if title else "the surface"))
    if metrics["border_on_walls_fraction"] > WALL_BORDER_WARNING:
        import logging

        logging.getLogger(__name__).warning(
            "%.0f%% of the extracted surface's border lies on the walls of U, not on Γ: the current ends on ∂U "
            "instead of spanning the curve (widen data.domain or scale the curve down)",
            100 * metrics["border_on_walls_fraction"])
    if len(mesh.faces) == 0:
        import logging

        logging.getLogger(__name__).warning(
            "the extracted surface is empty (|ω| < mesh.prune_delta=%g everywhere on the level set, or no level set): "
            "its distances are infinite, null in metrics.json; train longer or lower mesh.prune_delta", prune_delta)
    if exact is not None:
        pts = _sample_mesh(mesh, DISTANCE_SAMPLES)
        d = exact.distance(pts) if len(pts) else np.array([math.inf])
        metrics.update(exact_area=exact.area, mesh_area_rel_error=mesh.area / exact.area - 1,
                       mean_distance=float(d.mean()), max_distance=float(d.max()))
        if "mass_area" in metrics:
            metrics["mass_area_rel_error"] = metrics["mass_area"] / exact.area - 1
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        export_mesh_atomic(mesh, out / "mesh.ply")
        loops = [lp.numpy() for lp in boundary.loops]
        caption = title or "extracted surface"
        if "mesh_area" in metrics:
            caption += f"  (area {metrics['mesh_area']:.4f}"
            caption += f", exact {exact.area:.4f})" if exact is not None else ")"
        caption += rim_caption(metrics)
        render_surface(out / "surface.png", mesh.vertices, mesh.faces, loops, caption)
        write_metrics_json(out / "metrics.json", metrics)
    return metrics


def evaluate_minimal(data: MinimalSurfaceData, field, out_dir=None, title: str = "",
                     mesh: MeshSettings = DEFAULT_MESH, evaluation=None) -> dict:
    """Mesh the current, compare with the exact minimal surface where one is known (disk, catenoid); a minimal
    surface has no `eval:` settings (`evaluation` is None)."""
    settings = mesh.as_dict()
    if settings.pop("level") != "boundary":
        raise ConfigError(f"mesh.level={mesh.level!r}: a minimal surface has no target mesh to average f over; "
                          "use mesh.level=boundary")
    settings.pop("prune_relative")  # refused when non-zero by `evaluate_run`; not a setting of evaluate_surface
    return evaluate_surface(field, data.boundary, data.domain, exact_surface_for(data.boundary_cfg), out_dir,
                            title=title, **settings)
