"""Cut a triangle mesh along the zero set of a scalar field, by linear interpolation along the crossed edges.

``split_mesh`` keeps both sides and says which side each face is on (data_prep cuts body parts along planes
with it); ``clip_mesh`` keeps {g ≥ 0}. Cutting (rather than dropping every face that touches a rejected vertex)
puts the mesh boundary on the zero set of g instead of up to one grid cell inside it; on a disk meshed at 128³
that is the difference between −3% and ±0.3% of its area.
"""

from __future__ import annotations

import numpy as np


def _interpolate(x: np.ndarray, i: np.ndarray, j: np.ndarray, t: np.ndarray, axis: int) -> np.ndarray:
    """x[i] + t (x[j] - x[i]) along ``axis`` (the vertex axis of x)."""
    xi, xj = np.take(x, i, axis=axis), np.take(x, j, axis=axis)
    shape = [1] * x.ndim
    shape[axis] = len(t)
    return xi + t.reshape(shape) * (xj - xi)


def split_mesh(vertices: np.ndarray, faces: np.ndarray, g: np.ndarray, attributes: tuple[np.ndarray, ...] = (),
               vertex_axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    """Split every face that g changes sign across, so that no face straddles g = 0.

    A face with a vertex on each side is cut at g = 0 on its crossed edges: into three triangles, or two where
    its third vertex has g = 0 exactly (the cut passes through that vertex). Cut points are shared by the two
    faces of an edge and orientation is kept, so the result is the same surface, conforming along g = 0. A value
    that is zero up to rounding cuts an edge next to its vertex (a degenerate face): set such values to 0 first.

    Args:
        vertices (V, 3) (or any array whose ``vertex_axis`` has length V: (bodies, V, 3) cuts several meshes
        that share ``faces`` at once), faces (F, 3) int, g (V,) scalar per vertex;
        attributes: per-vertex arrays (V, ...) interpolated onto the new vertices like the positions.
    Returns:
        vertices (V + n_cut, ...): the old ones first, then one per crossed edge; faces (F', 3);
        parent (F',) the input face each output face comes from; side (F',) +1 / -1: the sign of g on the face
        (its vertices off the zero set all share it; +1 for a face on the zero set); the attributes at all
        vertices.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    g = np.asarray(g, dtype=np.float64)
    sign = np.sign(g).astype(np.int64)[faces]  # (F, 3)
    crossed = (sign > 0).any(1) & (sign < 0).any(1)
    has_zero = (sign == 0).any(1)
    whole = np.nonzero(~crossed)[0]
    three = np.nonzero(crossed & ~has_zero)[0]
    two = np.nonzero(crossed & has_zero)[0]
    # three-way: the lone vertex a first (its sign is the one the other two do not share), order kept
    s3 = sign[three]
    lone = np.where((s3 > 0).sum(1) == 1, np.argmax(s3 > 0, 1), np.argmax(s3 < 0, 1))
    f3 = np.take_along_axis(faces[three], (lone[:, None] + np.arange(3)[None]) % 3, 1)
    # two-way: the vertex on the zero set first, the crossed edge is then (b, c)
    zero = np.argmax(sign[two] == 0, 1)
    f2 = np.take_along_axis(faces[two], (zero[:, None] + np.arange(3)[None]) % 3, 1)
    a3, b3, c3 = f3.T
    a2, b2, c2 = f2.T
    edges = np.concatenate([np.stack([a3, b3], 1), np.stack([a3, c3], 1), np.stack([b2, c2], 1)])
    uniq, inv = np.unique(np.sort(edges, 1), axis=0, return_inverse=True)
    inv = len(g) + inv.reshape(-1)
    i, j = uniq[:, 0], uniq[:, 1]
    t = g[i] / (g[i] - g[j])  # g changes sign strictly along every crossed edge: the denominator is non-zero
    p_ab, p_ac, p_bc = np.split(inv, [len(three), 2 * len(three)])
    out = [
        (faces[whole], whole, np.where((sign[whole] < 0).any(1), -1, 1)),  # all on g = 0: side +1
        (np.stack([a3, p_ab, p_ac], 1), three, np.sign(g[a3]).astype(np.int64)),  # the lone vertex's side
        (np.stack([p_ab, b3, c3], 1), three, np.sign(g[b3]).astype(np.int64)),  # the other two's side
        (np.stack([p_ab, c3, p_ac], 1), three, np.sign(g[b3]).astype(np.int64)),
        (np.stack([a2, b2, p_bc], 1), two, np.sign(g[b2]).astype(np.int64)),
        (np.stack([a2, p_bc, c2], 1), two, np.sign(g[c2]).astype(np.int64)),
    ]
    new_faces, parent, side = (np.concatenate(x) for x in zip(*out))
    all_v = np.concatenate([vertices, _interpolate(vertices, i, j, t, vertex_axis)], axis=vertex_axis)
    all_attr = tuple(np.concatenate([np.asarray(x), _interpolate(np.asarray(x), i, j, t, 0)]) for x in attributes)
    return all_v, new_faces, parent, side, all_attr


def clip_mesh(vertices: np.ndarray, faces: np.ndarray, g: np.ndarray, attributes: tuple[np.ndarray, ...] = ()
              ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    """Keep the part of a mesh where g ≥ 0.

    Args:
        vertices (V, 3), faces (F, 3) int, g (V,) scalar per vertex;
        attributes: per-vertex arrays (V, ...) interpolated onto the new vertices like the positions.
    Returns:
        vertices (V', 3), faces (F', 3), attributes at the new vertices. Cut points are shared between
        the two faces of an edge, so the clipped mesh stays connected. Unused vertices are dropped.
    """
    all_v, out_f, _, side, all_attr = split_mesh(vertices, faces, g, attributes)
    out_f = out_f[side > 0]  # every face with no vertex below zero (g = 0 counts as inside)
    used, remap = np.unique(out_f, return_inverse=True)
    return all_v[used], remap.reshape(-1, 3), tuple(x[used] for x in all_attr)
