"""Join part meshes along shared polylines into one mesh: each part's border is zipped onto the seam's polyline,
and the parts then share the polyline's vertices (no gap, no crack, one consistently oriented surface).

A part's border near a seam (the rim its extraction left, a few grid cells from Γ) runs like its faces'
directed edges; the two parts of a seam run along it in opposite directions. Zipping adds a strip of triangles
between the rim and the polyline, oriented like the part (a rim edge a → b appears in the strip as b → a), so
the part's border becomes the polyline, traversed in the rim's direction; the other part traverses it the other
way, and every polyline edge ends up in exactly two faces, one of each part, in opposite directions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deepcurrents.errors import DeepCurrentsError
from deepcurrents.geometry.mesh_ops import compact, face_components
from deepcurrents.geometry.polyline_distance import closest_point_on_segments


class WeldError(DeepCurrentsError, ValueError):
    """Parts and seams that cannot be joined (no border near a seam, a seam used by a part twice, ...)."""


def border_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Border loops of a mesh, each traversed like the directed edges of its faces (vertex indices (n_i,))."""
    f = np.asarray(faces, dtype=np.int64)
    nxt: dict[int, int] = {}
    directed = {(int(a), int(b)) for a, b in f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)}
    for a, b in directed:
        if (b, a) not in directed:
            if a in nxt:
                raise WeldError(f"vertex {a} starts two border edges: the border is not a set of simple loops")
            nxt[a] = b
    loops, seen = [], set()
    for start in sorted(nxt):
        if start in seen:
            continue
        lp, v = [], start
        while v not in seen:
            seen.add(v)
            lp.append(v)
            if v not in nxt:
                raise WeldError(f"the border breaks off at vertex {v}")
            v = nxt[v]
        loops.append(np.asarray(lp, dtype=np.int64))
    return loops


def segment_lengths(points: np.ndarray) -> np.ndarray:
    """Lengths (n,) of the segments of a closed polyline (n, 3), segment i from vertex i to vertex i + 1."""
    return np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1)


def _arc_parameter(points: np.ndarray) -> np.ndarray:
    """Normalised cumulative arc length at each vertex of a closed polyline (n,) in [0, 1), starting at 0."""
    seg = segment_lengths(points)
    t = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    return t / max(float(seg.sum()), 1e-300)


def zip_rim(rim_points: np.ndarray, polyline: np.ndarray) -> list[tuple[tuple[str, int], ...]]:
    """Triangles of the strip from a rim (m, 3) to a closed polyline (n, 3), both in the rim's direction.

    Returns triangles as triples of ("r", i) / ("p", j) vertex references (rim vertex i, polyline vertex j),
    ordered so that a rim edge i → i+1 appears as i+1 → i (the strip continues the part's orientation) and a
    polyline edge as j → j+1. The polyline must already run in the rim's direction (`weld_parts` sees to it).
    """
    m, n = len(rim_points), len(polyline)
    j0 = int(np.argmin(np.linalg.norm(polyline - rim_points[0], axis=1)))
    poly = np.roll(polyline, -j0, axis=0)
    tr, tp = _arc_parameter(rim_points), _arc_parameter(poly)
    tr, tp = np.append(tr, 1.0), np.append(tp, 1.0)  # the loops close at parameter 1
    tris = []
    i = j = 0
    while i < m or j < n:
        advance_rim = j == n or (i < m and tr[i + 1] <= tp[j + 1])
        r, rn, p, pn = ("r", i % m), ("r", (i + 1) % m), ("p", (j + j0) % n), ("p", (j + 1 + j0) % n)
        if advance_rim:
            tris.append((r, p, rn))
            i += 1
        else:
            tris.append((r, p, pn))
            j += 1
    return tris


@dataclass
class WeldedMesh:
    """The assembled mesh and, per seam, the largest gap between each part's rim and the seam before welding
    (`loop_gap`: the Hausdorff distance of the rim and the seam's polyline)."""

    vertices: np.ndarray   # (V, 3)
    faces: np.ndarray      # (F, 3)
    seam_gaps: dict        # {seam name: {part name: largest rim-to-polyline distance}}


# Points per polyline segment at which `loop_gap` measures (the farthest point of a segment from the other curve
# may lie inside it: 16 points bound the error by 1/32 of a segment's length times the curves' angle).
GAP_SAMPLES_PER_SEGMENT = 16


def _densified(loop: np.ndarray, k: int) -> np.ndarray:
    """Points of a closed polyline (n, 3), k per segment starting at each vertex: (n·k, 3)."""
    t = (np.arange(k) / k)[None, :, None]
    return (loop[:, None] * (1 - t) + np.roll(loop, -1, axis=0)[:, None] * t).reshape(-1, 3)


def loop_gap(a: np.ndarray, b: np.ndarray, samples_per_segment: int = GAP_SAMPLES_PER_SEGMENT) -> float:
    """The largest distance from a point of closed polyline a (m, 3) to polyline b (n, 3) or back: the Hausdorff
    distance of the two curves, measured at `samples_per_segment` points of every segment to the other's
    segments."""
    import torch

    def one_way(x, y):
        y = torch.from_numpy(y)
        segments = torch.stack([y, torch.roll(y, -1, 0)], 1)
        return float(closest_point_on_segments(torch.from_numpy(_densified(x, samples_per_segment)), segments)[0].max())

    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return max(one_way(a, b), one_way(b, a))


# Rim and polyline vertices closer than this share of the seam's length are the same point (merged, not zipped):
# parts cut from one mesh and stored in float32 agree to ~1e-7 of their size; an extracted rim sits a grid cell away.
SAME_POINT_TOL = 1e-6


def _same_points(d: np.ndarray, nearest: np.ndarray, poly: np.ndarray) -> np.ndarray | None:
    """For a rim whose every vertex is a polyline vertex and back (a part cut from the mesh the polyline comes
    from), the polyline index of each rim vertex; else None. d: rim-to-polyline vertex distances (m, n);
    nearest: each rim vertex's nearest polyline vertex (m,)."""
    m, n = d.shape
    if m != n:
        return None
    tol = SAME_POINT_TOL * float(segment_lengths(poly).sum())
    if d[np.arange(m), nearest].max() > tol or len(np.unique(nearest)) != m:
        return None
    return nearest


def along(rim_points: np.ndarray, polyline: np.ndarray, near: np.ndarray) -> float:
    """How much a rim (m, 3) runs like a closed polyline (n, 3): Σ over rim edges of the rim's tangent · the
    polyline's tangent at the rim vertex's nearest polyline vertex `near` (m,); > 0 the same way, < 0 against."""
    tangent_r = np.roll(rim_points, -1, axis=0) - rim_points
    tangent_p = np.roll(polyline, -1, axis=0)[near] - polyline[near]
    return float((tangent_r * tangent_p).sum())


def nearest_border(distances: list[np.ndarray]) -> int:
    """Which border runs along a polyline, from each border's vertex distances to the polyline's vertices (m_k, n):
    the one with the smallest mean distance both ways (border → polyline and polyline → border), so that a speck
    of a border lying near a stretch of the polyline does not beat the rim that follows all of it."""
    return int(np.argmin([float(d.min(1).mean() + d.min(0).mean()) for d in distances]))


def weld_parts(parts: dict[str, tuple[np.ndarray, np.ndarray]], seams: dict[str, tuple[str, str, np.ndarray]]
               ) -> WeldedMesh:
    """One mesh from part meshes and the closed polylines they share.

    Args:
        parts: {name: (vertices (V_k, 3), faces (F_k, 3))}, each consistently oriented.
        seams: {seam name: (part a, part b, polyline (n, 3))}; for each, the border loop of each part that runs
            along the polyline (`nearest_border`) is zipped onto it.
    Returns:
        a `WeldedMesh`: the parts' vertices, then every seam's polyline vertices once; the parts' faces and the
        zip strips (a rim that is the polyline, vertex for vertex, is merged into it instead). Its remaining
        border is every part border that is no seam.
    Raises `WeldError` for an unknown part, a part border claimed by two seams, or parts that run along a seam
    in the same direction (they would not join into one oriented surface).
    """
    offsets, verts, faces = {}, [], []
    part_vertices = {name: np.asarray(v, dtype=np.float64) for name, (v, _) in parts.items()}
    total = 0
    for name, (_, f) in parts.items():
        offsets[name] = total
        verts.append(part_vertices[name])
        faces.append(np.asarray(f, dtype=np.int64) + total)
        total += len(part_vertices[name])
    borders = {name: border_loops(f) for name, (_, f) in parts.items()}
    remap = np.arange(total + sum(len(np.asarray(pl)) for _, _, pl in seams.values()))  # merged rim vertices
    used: dict[tuple[str, int], str] = {}
    gaps: dict = {}
    for seam, (pa, pb, polyline) in seams.items():
        poly = np.asarray(polyline, dtype=np.float64)
        base = total
        verts.append(poly)
        total += len(poly)
        gaps[seam] = {}
        directions = []
        for part in (pa, pb):
            if part not in parts:
                raise WeldError(f"seam {seam}: no part named {part!r} (parts: {', '.join(parts)})")
            v = part_vertices[part]
            if not borders[part]:
                raise WeldError(f"seam {seam}: part {part} has no border to weld")
            dists = [np.linalg.norm(v[lp][:, None] - poly[None], axis=2) for lp in borders[part]]  # (m_k, n)
            k = nearest_border(dists)
            if (part, k) in used:
                raise WeldError(f"seams {used[part, k]} and {seam} both claim border {k} of part {part}")
            used[part, k] = seam
            rim = borders[part][k]
            rim_pts = v[rim]
            near = dists[k].argmin(1)
            forward = along(rim_pts, poly, near) >= 0
            directions.append(forward)
            order = np.arange(len(poly)) if forward else np.arange(len(poly))[::-1]
            gaps[seam][part] = loop_gap(rim_pts, poly)
            same = _same_points(dists[k], near, poly)
            if same is not None:  # the rim is the polyline (parts cut from one mesh): share its vertices
                remap[offsets[part] + rim] = base + same
                continue
            for tri in zip_rim(rim_pts, poly[order]):
                faces.append(np.array([[offsets[part] + rim[i] if kind == "r" else base + order[i]
                                        for kind, i in tri]], dtype=np.int64))
        if directions[0] == directions[1]:
            raise WeldError(f"seam {seam}: parts {pa} and {pb} run along it in the same direction (one of them is "
                            "inside out); they cannot join into one oriented surface")

    f_all, used = compact(remap[np.concatenate(faces)])  # drop the merged rim vertices
    return WeldedMesh(np.concatenate(verts)[used], f_all, gaps)


def mesh_report(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """Whether a mesh is one closed, manifold, consistently oriented surface: trimesh's checks (watertight, winding),
    libigl's (edge- and vertex-manifold: a vertex whose faces form one fan) and χ."""
    import igl
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    edges = np.sort(mesh.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    f = np.asarray(faces, dtype=np.int64)
    igl_edge = igl.is_edge_manifold(f)  # libigl 2.6: (bool, per-face-edge flags, ...)
    igl_vertex = igl.is_vertex_manifold(f)  # per-vertex flags
    return {"watertight": bool(mesh.is_watertight), "winding_consistent": bool(mesh.is_winding_consistent),
            "edge_manifold": bool((counts <= 2).all()),
            "igl_edge_manifold": bool(igl_edge[0] if isinstance(igl_edge, tuple) else igl_edge),
            "igl_vertex_manifold": bool(np.all(igl_vertex[0] if isinstance(igl_vertex, tuple) else igl_vertex)),
            "border_edges": int((counts == 1).sum()),
            "euler_characteristic": int(mesh.euler_number), "faces": len(faces), "vertices": len(vertices)}


def largest_component(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """The largest edge-connected piece of a mesh, unreferenced vertices dropped: (vertices, faces, faces dropped).
    Marching cubes leaves specks of level set around a part (pruned islands); they are no part of its surface."""

    f = np.asarray(faces, dtype=np.int64)
    if len(f) == 0:
        return np.asarray(vertices), f, 0
    labels = face_components(f)
    keep = labels == np.bincount(labels).argmax()
    kept, used = compact(f[keep])
    return np.asarray(vertices)[used], kept, int(len(f) - keep.sum())


def fill_holes(vertices: np.ndarray, faces: np.ndarray, keep: set[int]) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Close every border loop but those in `keep` (indices into `border_loops(faces)`) with a fan about its vertex
    mean, oriented like the mesh (a border edge a → b gets the face b, a, centre). Returns (vertices, faces, the
    sizes of the loops filled). For the small holes pruning leaves inside a part; a part's rims are kept."""
    v, f = np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    new_v, new_f, sizes = [v], [f], []
    total = len(v)
    for k, lp in enumerate(border_loops(f)):
        if k in keep:
            continue
        new_v.append(v[lp].mean(0, keepdims=True))
        new_f.append(np.stack([np.roll(lp, -1), lp, np.full(len(lp), total)], 1))
        total += 1
        sizes.append(len(lp))
    return np.concatenate(new_v), np.concatenate(new_f), sizes
