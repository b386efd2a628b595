"""Seams as handles: an edit of one shared loop drives both parts that end on it.

A part's current is ω = ∇f + α_Γ with Γ its loops in its prepared frame, and its surface ends exactly on Γ (α is
singular there). A seam is one loop of two parts, so editing it means: transform the polyline once, in the body's
frame, and hand each of the two parts its own copy in its own prepared frame and loop order (the seam's vertex
correspondence). Both parts then end on the same edited curve, and welding joins them there again. The edit
itself is `deepcurrents.geometry.loops.edit_loop` (the viewer's, with a seam's turn and tilt).
"""

from __future__ import annotations

import numpy as np

from deepcurrents.geometry.loops import blend_loops
from deepcurrents.geometry.rigid import kabsch_rotation
from deepcurrents.stitching.seams import Seam, to_prepared_frame


def interpolate_loop(poly_a: np.ndarray, poly_b: np.ndarray, t: float) -> np.ndarray:
    """The seam of body a moved a share t of the way to the shape of the same seam of body b, vertex by vertex
    (every body is cut along the same source vertices: vertex i is the same anatomical point in both). Body b's
    seam is first moved rigidly onto a's (centroids, then the rotation that best aligns them), so that t changes
    the seam's shape and size, not where a's limb is posed: t = 1 is b's wrist on a's arm."""
    a, b = np.asarray(poly_a, dtype=np.float64), np.asarray(poly_b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"seams of {len(a)} and {len(b)} vertices are not the same seam of two bodies")
    ca, cb = a.mean(0), b.mean(0)
    aligned = (b - cb) @ kabsch_rotation(b - cb, a - ca).T + ca
    return blend_loops([a], [aligned], t)[0]


def edited_part_loops(body: dict[str, dict], seam: Seam, polyline: np.ndarray) -> dict[str, list[np.ndarray]]:
    """The loops of the seam's two parts with that seam replaced by `polyline` (n, 3), in each part's frame.

    body: `read_body_parts` arrays of (at least) the two parts; polyline: the edited seam in the body's frame, in
    part a's loop order (as `prepared_body` gives it). Returns {part: its loops as points (n_i, 3) in its prepared
    frame}: part a's seam loop is the polyline in a's order, part b's the same points in b's order; every other
    loop as prepared.
    """
    polyline = np.asarray(polyline, dtype=np.float64)
    if polyline.shape != (len(seam.correspondence), 3):
        raise ValueError(f"seam {seam.part_a}-{seam.part_b} has {len(seam.correspondence)} vertices; the edited "
                         f"polyline has shape {polyline.shape}")
    in_b_order = np.empty_like(polyline)
    in_b_order[seam.correspondence[:, 1]] = polyline[seam.correspondence[:, 0]]
    out = {}
    for part, k, points in ((seam.part_a, seam.loop_a, polyline), (seam.part_b, seam.loop_b, in_b_order)):
        arrays = body[part]
        loops = [np.asarray(arrays["vertices"], dtype=np.float64)[lp] for lp in arrays["loops"]]
        loops[k] = to_prepared_frame(points, arrays)
        out[part] = loops
    return out


def deformed_part(arrays: dict, loops: list[np.ndarray]) -> np.ndarray:
    """A part's mesh (V, 3), prepared frame, with its loops moved to `loops` (points (n_i, 3), its loop order) and
    the rest following by its harmonic weights: V + W D, D the loops' displacements (W's rows at loop vertices
    are the identity, so the deformed border is `loops` exactly; data_prep's augmentation moves shapes this way)."""
    v = np.asarray(arrays["vertices"], dtype=np.float64)
    moved = np.concatenate([np.asarray(lp, dtype=np.float64) for lp in loops])
    d = moved - v[np.asarray(arrays["loop_vertices"])]
    return v + np.asarray(arrays["harmonic_weights"], dtype=np.float64) @ d
