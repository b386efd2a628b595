"""Per-face quantities of triangle meshes, area-uniform sampling and closest points: the one home of these operations.

A mesh is vertices (V, 3) and faces (F, 3) of vertex indices; face i's normal is right-handed with its vertex
order. The per-face functions compute in float64 unless given `dtype=None` (then in the vertices' own dtype, as
data_prep does for its float32 meshes).
"""

from __future__ import annotations

import numpy as np

# Normals of faces whose cross product is shorter than this stay (near) zero instead of dividing by ~0.
NORMAL_EPS = 1e-300
# Cell growth per try of `coarsened`: small steps keep the result close to the face budget.
CLUSTER_GROWTH = 1.15


def manifold_problem(F: np.ndarray) -> str | None:
    """What keeps triangles (F, 3) from being an oriented manifold surface, in words (with an example element):
    an edge of more than two faces, two faces running one edge the same way, or boundary loops touching at a
    vertex; None if nothing (the boundary loops of such a surface are simple and oriented by its faces)."""
    F = np.asarray(F, dtype=np.int64)
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])  # half-edges a -> b
    und, counts = np.unique(np.sort(E, axis=1), axis=0, return_counts=True)
    if (counts > 2).any():
        e = tuple(int(i) for i in und[np.argmax(counts > 2)])
        n = int((counts > 2).sum())
        return (f"{n} non-manifold edge{'s' if n > 1 else ''} (shared by more than 2 faces), e.g. edge {e}: repair "
                "the mesh first (e.g. trimesh or MeshLab)")
    d, dcounts = np.unique(E, axis=0, return_counts=True)
    if (dcounts > 1).any():
        e = tuple(int(i) for i in d[np.argmax(dcounts > 1)])
        return (f"faces are not consistently oriented: half-edge {e} is used by two faces: orient the mesh first "
                "(e.g. trimesh.repair.fix_winding)")
    boundary = und[counts == 1]
    if len(boundary):
        per_vertex = np.bincount(boundary.ravel())
        if (per_vertex > 2).any():
            return f"non-manifold vertex {int(np.argmax(per_vertex > 2))}: several boundary loops touch there"
    return None


def compact(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop unreferenced vertices. Returns (new faces, kept original vertex indices in increasing order)."""
    kept, inverse = np.unique(F, return_inverse=True)
    return inverse.reshape(F.shape).astype(np.int64), kept.astype(np.int64)


def face_components(F: np.ndarray) -> np.ndarray:
    """Per-face component id (faces connected through shared edges, libigl's facet_components)."""
    import igl

    _, labels = igl.facet_components(np.ascontiguousarray(F, dtype=np.int64))
    return np.asarray(labels, dtype=np.int64)


def cluster_vertices(vertices: np.ndarray, faces: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering on a grid of spacing `cell`: the vertices (V, 3) in one cell become their mean, faces
    (F, 3) that lose a corner to the merge are dropped, and the rest keep their vertex order (so orientation).
    A coarser mesh of the same surface, within about a cell of it, with no holes punched into it (unlike a random
    subset of faces). Returns (vertices (V', 3), faces (F', 3))."""
    v = np.asarray(vertices, dtype=np.float64)
    keys = np.floor((v - v.min(0)) / cell).astype(np.int64)
    _, cluster = np.unique(keys, axis=0, return_inverse=True)
    cluster = cluster.reshape(-1)
    counts = np.bincount(cluster)
    merged = np.stack([np.bincount(cluster, weights=v[:, k]) for k in range(3)], 1) / counts[:, None]
    f = cluster[np.asarray(faces, dtype=np.int64)]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    # two faces on the same three clusters (either orientation) are one face twice: keep the first
    _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
    f, kept = compact(f[np.sort(first)])
    return merged[kept], f


def coarsened(vertices: np.ndarray, faces: np.ndarray, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """The mesh itself if it has at most `max_faces` faces, else `cluster_vertices` at the finest cell (from the
    mean edge length, growing by CLUSTER_GROWTH) that brings it under `max_faces`."""
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) <= max_faces:
        return np.asarray(vertices, dtype=np.float64), faces
    v = np.asarray(vertices, dtype=np.float64)
    cell = float(np.linalg.norm(v[faces[:, 0]] - v[faces[:, 1]], axis=1).mean())
    if not cell > 0:  # every edge of zero length: one cell of the bounding box's size (or 1)
        cell = float(np.ptp(v, axis=0).max()) or 1.0
    while True:
        out = cluster_vertices(v, faces, cell)
        if len(out[1]) <= max_faces:
            return out
        cell *= CLUSTER_GROWTH


def face_cross(vertices: np.ndarray, faces: np.ndarray, dtype=np.float64) -> np.ndarray:
    """(b − a) × (c − a) per face (F, 3): the normal scaled by twice the face's area."""
    tri = np.asarray(vertices, dtype=dtype)[np.asarray(faces)]
    return np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])


def face_normals(vertices: np.ndarray, faces: np.ndarray, dtype=np.float64, eps: float = NORMAL_EPS) -> np.ndarray:
    """Unit face normals (F, 3), right-handed with each face's vertex order (degenerate faces: 0)."""
    n = face_cross(vertices, faces, dtype)
    eps = max(eps, float(np.finfo(n.dtype).tiny))  # 1e-300 would round to 0 in float32
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), np.asarray(eps, n.dtype))


def face_areas(vertices: np.ndarray, faces: np.ndarray, dtype=np.float64) -> np.ndarray:
    """Area of each face (F,)."""
    return 0.5 * np.linalg.norm(face_cross(vertices, faces, dtype), axis=1)


def face_areas_torch(vertices, faces):
    """Area of each face (F,) of torch tensors, in the vertices' dtype (torch's norm rounds differently from
    numpy's in the last bit: the training streams draw faces with these weights, so they keep this one)."""
    import torch

    tri = vertices[faces]
    return 0.5 * torch.linalg.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], dim=-1).norm(dim=-1)


def mesh_area(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Total area of a triangle mesh (float64); 0 for no faces."""
    if len(faces) == 0:
        return 0.0
    return float(face_areas(vertices, np.asarray(faces, np.int64)).sum())


def sample_surface(vertices: np.ndarray, faces: np.ndarray, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """n points uniform by area (float64) and the index of the face each lies on. → (n, 3), (n,)."""
    rng = np.random.default_rng(seed)
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    area = face_areas(vertices, faces)
    face = rng.choice(len(faces), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[face]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0]), face


def closest_points_on_mesh(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Euclidean closest points on a triangle mesh (libigl AABB tree, CPU).

    Args: points (N, 3); vertices (V, 3); faces (F, 3).
    Returns: squared distances (N,), index of the closest face (N,), closest points (N, 3), float64/int64.
    """
    import igl

    p = np.ascontiguousarray(points, dtype=np.float64)
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    sqd, face, closest = igl.point_mesh_squared_distance(p, v, f)
    return np.asarray(sqd), np.asarray(face, dtype=np.int64), np.asarray(closest)
