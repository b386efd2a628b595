"""Distances between a target mesh Σ and a reconstruction Σ* (Table 1's protocol and the usual companions).

All distances are *mean Euclidean distances* (not squared), estimated with points sampled uniformly by area:

    chamfer_target_to_recon = E_{y∼U(Σ)} dist(y, Σ*)      (the paper's "unidirectional Chamfer", Table 1)
    chamfer_recon_to_target = E_{y∼U(Σ*)} dist(y, Σ)
    chamfer_symmetric       = ½ (chamfer_target_to_recon + chamfer_recon_to_target)
    normal_consistency      = ½ (E_Σ |n·n*| + E_Σ* |n*·n|)  at closest points (unsigned: 1 = parallel)
    fscore@τ                = 2PR/(P+R), P = P_{Σ*}(dist to Σ < τ), R = P_Σ(dist to Σ* < τ)
    boundary error          = mean distance from the border of Σ* to Γ, from Γ to the border of Σ*,
                              and their mean

Distances to a mesh are exact point-to-triangle distances (libigl), so only the sampling is random.
"""

from __future__ import annotations

import numpy as np
import torch
import trimesh

from deepcurrents.config.evaluation import DEFAULT_FSCORE_TAU, RECONSTRUCTION_SAMPLES
from deepcurrents.geometry.mesh_ops import closest_points_on_mesh, face_normals, mesh_area, sample_surface  # noqa: F401 (re-exported)
from deepcurrents.geometry.polyline_distance import closest_point_on_segments

# Points per unit length sampled along the borders for the boundary error (spacing 1e-3).
BORDER_SAMPLES_PER_UNIT = 1000


def border_segments(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Edges used by exactly one face: (E, 2, 3)."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    edges = mesh.edges_sorted
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    border = uniq[counts == 1]
    return np.asarray(vertices, dtype=np.float64)[border]


def sample_segments(segments: np.ndarray, per_unit: float = BORDER_SAMPLES_PER_UNIT) -> np.ndarray:
    """Points along segments (S, 2, 3), about `per_unit` per unit length, endpoints included."""
    if len(segments) == 0:
        return np.zeros((0, 3))
    out = []
    for a, b in segments:
        k = max(2, int(np.ceil(np.linalg.norm(b - a) * per_unit)) + 1)
        t = np.linspace(0, 1, k)[:, None]
        out.append(a + t * (b - a))
    return np.concatenate(out)


def _one_way(src_pts, src_normals, dst_vertices, dst_faces, dst_normals):
    sqd, face, _ = closest_points_on_mesh(src_pts, dst_vertices, dst_faces)
    dist = np.sqrt(np.maximum(sqd, 0))
    cos = np.abs((src_normals * dst_normals[face]).sum(1))
    return dist, cos


def compare_meshes(target_vertices, target_faces, recon_vertices, recon_faces, n_samples: int = RECONSTRUCTION_SAMPLES,
                   tau: float = DEFAULT_FSCORE_TAU, seed: int = 0) -> dict:
    """The distances of the module docstring between a target and a reconstruction (both (V,3), (F,3)).

    An empty reconstruction gives infinite distances and zero scores (a failed extraction stays visible).
    """
    tv, tf = np.asarray(target_vertices, np.float64), np.asarray(target_faces, np.int64)
    rv, rf = np.asarray(recon_vertices, np.float64), np.asarray(recon_faces, np.int64)
    if len(rf) == 0:
        return {"chamfer_target_to_recon": float("inf"), "chamfer_recon_to_target": float("inf"),
                "chamfer_symmetric": float("inf"), "normal_consistency": 0.0, f"fscore@{tau:g}": 0.0,
                f"precision@{tau:g}": 0.0, f"recall@{tau:g}": 0.0}
    tn, rn = face_normals(tv, tf), face_normals(rv, rf)
    ty, tface = sample_surface(tv, tf, n_samples, seed)
    ry, rface = sample_surface(rv, rf, n_samples, seed + 1)
    d_t2r, cos_t = _one_way(ty, tn[tface], rv, rf, rn)
    d_r2t, cos_r = _one_way(ry, rn[rface], tv, tf, tn)
    precision, recall = float((d_r2t < tau).mean()), float((d_t2r < tau).mean())
    fscore = 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)
    a, b = float(d_t2r.mean()), float(d_r2t.mean())
    return {"chamfer_target_to_recon": a, "chamfer_recon_to_target": b, "chamfer_symmetric": 0.5 * (a + b),
            "normal_consistency": 0.5 * (float(cos_t.mean()) + float(cos_r.mean())),
            f"fscore@{tau:g}": fscore, f"precision@{tau:g}": precision, f"recall@{tau:g}": recall}


def boundary_error(recon_vertices, recon_faces, gamma_segments, per_unit: float = BORDER_SAMPLES_PER_UNIT) -> dict:
    """Mean distances between the border of the reconstruction and Γ (segments (S, 2, 3)), both ways.

    The border of Σ* includes any hole the pruning opened; those count as boundary error on purpose.
    """
    gamma = np.asarray(gamma_segments, np.float64)
    border = border_segments(np.asarray(recon_vertices, np.float64), np.asarray(recon_faces, np.int64)) \
        if len(recon_faces) else np.zeros((0, 2, 3))
    if len(border) == 0:
        return {"boundary_recon_to_gamma": float("inf"), "boundary_gamma_to_recon": float("inf"),
                "boundary_error": float("inf"), "recon_border_length": 0.0}
    pb = torch.from_numpy(sample_segments(border, per_unit))
    pg = torch.from_numpy(sample_segments(gamma, per_unit))
    d_b2g, _, _ = closest_point_on_segments(pb, torch.from_numpy(gamma))
    d_g2b, _, _ = closest_point_on_segments(pg, torch.from_numpy(border))
    a, b = float(d_b2g.mean()), float(d_g2b.mean())
    length = float(np.linalg.norm(border[:, 1] - border[:, 0], axis=1).sum())
    return {"boundary_recon_to_gamma": a, "boundary_gamma_to_recon": b, "boundary_error": 0.5 * (a + b),
            "recon_border_length": length}
