"""Evaluation of a reconstruction (Table 1): mesh the current over the datamodule's box, orient the mesh along −ω,
and compare it with the target (Chamfer both ways, F-score, normal consistency, boundary error, areas;
`deepcurrents.mesh_comparison`). Shape spaces compare each decoded shape the same way."""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np
import torch

from deepcurrents.config.evaluation import ReconstructionEval
from deepcurrents.config.mesh import DEFAULT_MESH, MeshSettings
from deepcurrents.current import current_in_chunks, field_device_dtype
from deepcurrents.data.reconstruction import ReconstructionData, TargetSurface
from deepcurrents.geometry.biot_savart import biot_savart
from deepcurrents.geometry.mesh_ops import closest_points_on_mesh, face_cross
from deepcurrents.mesh_comparison import boundary_error, compare_meshes, mesh_area, sample_surface
from deepcurrents.meshing import MeshingError, extract_surface, grid_spacing
from deepcurrents.render import render_comparison
from deepcurrents.surface_rims import rim_caption, rim_metrics
from deepcurrents.utils.atomic import atomic_path, export_mesh_atomic, write_metrics_json
from deepcurrents.utils.modes import evaluates

# The reconstruction evaluation of a run that sets no `eval:` (the paper's: 100k points, τ = 0.01).
DEFAULT_EVAL = ReconstructionEval()

log = logging.getLogger(__name__)

# Target points at which the orientation of ω is checked against the target normal (oriented consistency).
ORIENTATION_SAMPLES = 20_000
# Area samples of the target whose mean f is the level with `mesh.level=surface`: the mean's sampling error is
# std(f on Σ) / √n ≈ 1e-5 on the hands (std 0.0016-0.0026), far below the level shifts (5e-4) that visibly move a
# hand's Chamfer.
LEVEL_SAMPLES = 20_000
# The seed of those samples (fixed: every evaluation of a run meshes at the same level for the same field).
LEVEL_SEED = 12345


def level_points(mesh: MeshSettings, vertices: torch.Tensor, faces: torch.Tensor, loops: list[torch.Tensor]
                 ) -> torch.Tensor:
    """The points f is averaged over for the level s of a target (vertices (V, 3), faces (F, 3), loops of vertex
    indices): its boundary vertices (the paper) or, with `mesh.level=surface`, area samples of it. → (P, 3)."""
    if mesh.level == "surface":
        y, _ = sample_surface(vertices.numpy(), faces.numpy(), LEVEL_SAMPLES, LEVEL_SEED)
        return torch.as_tensor(y, dtype=vertices.dtype)
    return vertices[torch.cat(loops)]


def _omega_at(field, x: np.ndarray, segments: torch.Tensor, chunk: int = 8192) -> torch.Tensor:
    """ω = ∇f + α at points x (n, 3), without a training graph, as float64 on the CPU."""
    device, dtype = field_device_dtype(field)
    seg = segments.to(device, dtype)
    xs = torch.as_tensor(np.asarray(x), device=device, dtype=dtype)
    return current_in_chunks(field, xs, lambda xc: biot_savart(xc, seg), None, chunk).omega.double().cpu()


def orient_like_current(field, segments: torch.Tensor, vertices: np.ndarray, faces: np.ndarray,
                        n: int = ORIENTATION_SAMPLES) -> np.ndarray:
    """The faces of an extracted mesh, reversed if need be so that their normals point along −ω on average.

    Loops oriented like the target's faces give ω ∝ −n_target, so after this the reconstruction is oriented
    like the target (same colours in the renders, comparable normals in mesh.ply). Marching cubes' own winding
    depends on the grid's axis order and is not used. One global flip: a reconstruction is one oriented sheet.
    """
    if len(faces) == 0:
        return faces
    pick = np.random.default_rng(0).choice(len(faces), size=min(n, len(faces)), replace=False)
    nf = face_cross(vertices, faces[pick], dtype=None)
    w = _omega_at(field, vertices[faces[pick]].mean(1), segments).numpy()
    return faces if float((-(w * nf).sum(1)).sum()) >= 0 else faces[:, ::-1].copy()


def oriented_normal_consistency(field, target: TargetSurface, recon_vertices: np.ndarray, recon_faces: np.ndarray,
                                n: int = ORIENTATION_SAMPLES, seed: int = 0, chunk: int = 8192) -> float:
    """E_{y∼U(Σ)} ⟨−ω̂(c(y)), n(y)⟩ with c(y) the closest point of Σ* (1: ω points against the target normal,
    as α's convention makes it for loops oriented like the faces; −1: the current is reversed)."""
    if len(recon_faces) == 0:
        return 0.0
    y, face = sample_surface(target.vertices.numpy(), target.faces.numpy(), n, seed)
    _, _, c = closest_points_on_mesh(y, recon_vertices, recon_faces)
    w = _omega_at(field, c, target.segments(), chunk)
    w = w / w.norm(dim=-1, keepdim=True).clamp_min(1e-30)
    return float((-(w * target.face_normals.double()[torch.from_numpy(face)]).sum(-1)).mean())


def evaluate_reconstruction(data: ReconstructionData, field, out_dir=None, title: str = "",
                            mesh: MeshSettings = DEFAULT_MESH, evaluation: ReconstructionEval = DEFAULT_EVAL) -> dict:
    """Mesh the current over `data.mesh_bounds`³ and compare it with `data.target` (`compare_with_target`) with
    the run's `eval:` sample count and F-score threshold."""
    return compare_with_target(field, data.target, data.mesh_bounds, evaluation.samples, evaluation.fscore_tau,
                               out_dir, title, mesh)[0]


@evaluates("field")
def compare_with_target(field, target: TargetSurface, mesh_bounds, eval_samples: int, fscore_tau: float,
                        out_dir=None, title: str = "", mesh: MeshSettings = DEFAULT_MESH
                        ) -> tuple[dict, tuple[np.ndarray, np.ndarray]]:
    """The metrics of a current against a target mesh, and the oriented reconstruction (vertices (V, 3), faces (F, 3)).

    Writes to out_dir: mesh.ply (the reconstruction), comparison.png (target beside reconstruction),
    metrics.json and metrics.csv. The metrics include the rim check of every loop of the target and the closed
    pieces (`deepcurrents.surface_rims`); its warnings are logged, listed under ``surface_warnings`` (the one
    value that is not a number) and named in the picture's caption. `mesh.mass_samples` is unused (the area of a
    reconstruction is measured on its mesh). A current without a level set in the box gives an empty mesh and
    infinite distances, not an exception.
    """

    t = target
    seg = t.segments()
    metrics: dict = {}  # numbers, and the list of surface_warnings
    cell = grid_spacing(tuple(mesh_bounds), mesh.resolution, mesh.adaptive)
    try:
        surf = extract_surface(field, seg, mesh.resolution, tuple(mesh_bounds), mesh.prune_delta,
                               mesh.trim_outside_boundary, level_points=level_points(mesh, t.vertices, t.faces, t.loops),
                               adaptive=mesh.adaptive, prune_relative=mesh.prune_relative,
                               level_blend_radius=mesh.level_blend_radius)
        rv = np.asarray(surf.mesh.vertices)
        rf = orient_like_current(field, seg, rv, np.asarray(surf.mesh.faces))
        metrics.update(level=surf.level, level_set_faces=surf.level_set_faces)
    except MeshingError as e:
        log.warning("no surface extracted: %s", e)
        rv, rf = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        metrics.update(level=float("nan"), level_set_faces=0)
    tv, tf = t.vertices.numpy(), t.faces.numpy()
    metrics.update(compare_meshes(tv, tf, rv, rf, eval_samples, fscore_tau))
    metrics.update(boundary_error(rv, rf, seg.numpy()))
    metrics["oriented_normal_consistency"] = oriented_normal_consistency(field, t, rv, rf)
    recon_area = mesh_area(rv, rf)
    metrics.update(mesh_faces=len(rf), mesh_area=recon_area, target_area=float(t.face_areas.sum()))
    metrics["mesh_area_rel_error"] = recon_area / metrics["target_area"] - 1
    metrics.update(rim_metrics(rv, rf, t.loop_points(), cell, t.name))
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        if len(rf):
            import trimesh

            export_mesh_atomic(trimesh.Trimesh(rv, rf, process=False), out / "mesh.ply")
        caption = (f"{t.name}  {title}  Chamfer Σ→Σ* {metrics['chamfer_target_to_recon']:.4f}, "
                   f"Σ*→Σ {metrics['chamfer_recon_to_target']:.4f}, F@{fscore_tau:g} "
                   f"{metrics[f'fscore@{fscore_tau:g}']:.3f}")
        caption += rim_caption(metrics)
        render_comparison(out / "comparison.png", (tv, tf), (rv, rf), t.loop_points(), caption)
        write_metrics_json(out / "metrics.json", {"target": t.name, **metrics})
        numbers = {k: v for k, v in metrics.items() if k != "surface_warnings"}
        with atomic_path(out / "metrics.csv") as tmp, open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=["target", *numbers])
            writer.writeheader()
            writer.writerow({"target": t.name, **numbers})
    return metrics, (rv, rf)
