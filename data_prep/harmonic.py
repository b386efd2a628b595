"""Harmonic skinning weights: each boundary vertex's indicator, extended harmonically into the interior."""

from __future__ import annotations

import igl
import numpy as np
import scipy.sparse.linalg as spla

from data_prep.errors import DataPrepError
from data_prep.settings import LAPLACIANS


def harmonic_weights(
    V: np.ndarray, F: np.ndarray, boundary: np.ndarray, where: str = "mesh", laplacian: str = "cotangent"
) -> np.ndarray:
    """Harmonic extension of boundary indicators with the cotangent Laplacian.

    ``laplacian``: "cotangent" (``igl.cotmatrix``; its weights are negative across obtuse angles, so W
    can leave [0, 1] on meshes with very obtuse triangles) or "intrinsic_delaunay" (the cotangent
    Laplacian of the intrinsic Delaunay triangulation, ``igl.intrinsic_delaunay_cotmatrix``: non-negative
    edge weights, hence a discrete maximum principle, W in [0, 1]; same surface, same linear precision).

    Args:
        V: (n, 3) vertices; F: (m, 3) faces; boundary: (b,) vertex indices (all loops concatenated).
    Returns:
        W: (n, b) float64 with W[boundary] = identity and L W = 0 on interior rows, where L is
        libigl's cotangent matrix. Rows sum to 1 (constants are harmonic), and on a planar mesh an
        affine map of the boundary is reproduced exactly in the interior (linear precision).
        One sparse LU factorization of the interior block serves all b right-hand sides.
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    boundary = np.asarray(boundary, dtype=np.int64)
    n, b = len(V), len(boundary)
    if laplacian == "cotangent":
        L = igl.cotmatrix(V, F).tocsr()
    elif laplacian == "intrinsic_delaunay":
        L = igl.intrinsic_delaunay_cotmatrix(V, F)[0].tocsr()
    else:
        raise DataPrepError(where, f"unknown laplacian {laplacian!r}; choose from {LAPLACIANS}")
    if not np.isfinite(L.data).all():
        raise DataPrepError(where, "cotangent Laplacian is not finite (degenerate, zero-area triangles)")
    interior = np.setdiff1d(np.arange(n), boundary)
    W = np.zeros((n, b))
    W[boundary, np.arange(b)] = 1.0
    if len(interior):
        L_ii = L[interior][:, interior].tocsc()
        L_ib = L[interior][:, boundary]
        try:
            lu = spla.splu(-L_ii)  # -L_ii is symmetric positive definite on a connected mesh with boundary
        except RuntimeError as err:
            raise DataPrepError(where, f"harmonic system is singular ({err})") from err
        rhs = L_ib.toarray()
        # One column at a time: faster here than SuperLU's multi-column solve.
        for k in range(b):
            W[interior, k] = lu.solve(rhs[:, k].copy())
    if not np.isfinite(W).all():
        raise DataPrepError(where, "harmonic weights are not finite")
    return W
