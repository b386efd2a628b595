"""Small pure mesh operations of the data stage, one per step of the pipeline.

Shapes: ``V`` (n_vertices, 3) float64, ``F`` (n_faces, 3) int64, loops are int64 arrays of vertex indices.
Every check raises :class:`DataPrepError` naming ``where`` (a file or mesh name) and the problem.
"""

from __future__ import annotations

import igl
import numpy as np

from data_prep.errors import DataPrepError
from deepcurrents.geometry.mesh_ops import (  # noqa: F401 (re-exported: one home for mesh ops)
    compact,
    face_components,
    face_normals,
    manifold_problem,
)
from deepcurrents.geometry.rigid import kabsch_rotation  # noqa: F401 (re-exported: one home for the fit)

# Coordinates are rounded to this many decimals before they decide an order (loop order, loop start,
# component order), so that the order does not depend on float summation order (vertex permutations).
ORDER_DECIMALS = 6


# A vertex this many robust extents (1st-99th percentile span) away from the median is a broken coordinate,
# not part of a body mesh; caught here before the Laplacian's cotangents turn it into "not finite".
OUTLIER_SPANS = 1e3


def check_mesh(V: np.ndarray, F: np.ndarray, where: str) -> None:
    """Raise unless V is a finite (n, 3) array and F an (m, 3) array of valid, non-repeating indices."""
    if V.ndim != 2 or V.shape[1] != 3 or len(V) == 0:
        raise DataPrepError(where, f"expected vertices of shape (n>0, 3), got {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
        raise DataPrepError(where, f"expected triangle faces of shape (m>0, 3), got {F.shape}")
    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        raise DataPrepError(
            where, f"{int(bad.sum())} vertices have NaN or infinite coordinates (first: vertex {int(np.argmax(bad))})"
        )
    centre = np.median(V, axis=0)
    span = max(float((np.percentile(V, 99, axis=0) - np.percentile(V, 1, axis=0)).max()), 1e-12)
    far = np.abs(V - centre).max(axis=1) > OUTLIER_SPANS * span
    if far.any():
        k = int(np.argmax(far))
        raise DataPrepError(where, f"vertex {k} lies at {V[k].tolist()}, more than {OUTLIER_SPANS:g} times the "
                                   f"mesh's extent ({span:.3g}) from its centre: a broken coordinate")
    if F.min() < 0 or F.max() >= len(V):
        raise DataPrepError(where, f"face indices out of range [0, {len(V)}): min {F.min()}, max {F.max()}")
    rep = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    if rep.any():
        raise DataPrepError(where, f"{int(rep.sum())} faces repeat a vertex (first: face {int(np.argmax(rep))})")


def _directed_edges(F: np.ndarray) -> np.ndarray:
    """(3m, 2) half-edges a->b of every face, in face order."""
    return np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])


def check_manifold(F: np.ndarray, where: str) -> None:
    """Raise on edges shared by more than two faces, inconsistent face orientation, or boundary vertices
    where several boundary loops touch (non-manifold vertices): `mesh_ops.manifold_problem`."""
    problem = manifold_problem(F)
    if problem:
        raise DataPrepError(where, problem)


def order_components(V: np.ndarray, F: np.ndarray, labels: np.ndarray) -> list[np.ndarray]:
    """Face masks of the components, largest first; ties by centroid x, then y, then z (rounded)."""
    keys, masks = [], []
    for c in np.unique(labels):
        mask = labels == c
        centroid = np.round(V[np.unique(F[mask])].mean(axis=0), ORDER_DECIMALS)
        keys.append((-int(mask.sum()), *centroid.tolist()))
        masks.append(mask)
    return [masks[i] for i in sorted(range(len(masks)), key=lambda i: keys[i])]


def boundary_loops(V: np.ndarray, F: np.ndarray, where: str) -> list[np.ndarray]:
    """Boundary loops, each oriented like the faces, in a deterministic, vertex-numbering-free order.

    Orientation: consecutive loop vertices (a, b) form a half-edge a->b of a face, so the loop runs
    counter-clockwise seen from the side the face normals point to (the surface lies to its left).
    Loop order: more vertices first; ties by loop centroid x, then y, then z (rounded).
    Each loop starts at its vertex with the smallest (x, y, z), lexicographically (rounded).
    Uses only geometry and connectivity, so permuting the vertices gives the same loops.
    """
    raw = igl.boundary_loop_all(np.ascontiguousarray(F, dtype=np.int64))
    if len(raw) == 0:
        raise DataPrepError(where, "the selected part has no boundary (it is a closed surface)")
    half_edges = {(int(a), int(b)) for a, b in _directed_edges(F)}
    loops, keys = [], []
    for loop in raw:
        loop = np.asarray(loop, dtype=np.int64)
        if len(loop) < 3:
            raise DataPrepError(where, f"degenerate boundary loop of {len(loop)} vertices")
        if (int(loop[0]), int(loop[1])) not in half_edges:
            loop = loop[::-1]
        nxt = np.roll(loop, -1)
        if not all((int(a), int(b)) in half_edges for a, b in zip(loop, nxt)):
            raise DataPrepError(where, "a boundary loop does not follow the face orientation")
        P = np.round(V[loop], ORDER_DECIMALS)
        start = np.lexsort((P[:, 2], P[:, 1], P[:, 0]))[0]
        loop = np.roll(loop, -start)
        loops.append(loop)
        keys.append((-len(loop), *np.round(V[loop].mean(axis=0), ORDER_DECIMALS).tolist()))
    return [loops[i] for i in sorted(range(len(loops)), key=lambda i: keys[i])]
