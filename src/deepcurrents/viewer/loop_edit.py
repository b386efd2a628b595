"""Edits of one boundary loop, as the viewer's per-loop controls apply them (control points, scale, rotation,
translation), and the loop's direction as colours.

A loop is a closed polyline (b, 3), last vertex → first. Control points are `n_control` vertices spaced evenly
in arc length; a displacement of control point k moves the loop by a periodic hat function of arc length that is
1 at k and falls to 0 at its neighbours, so the hats sum to 1 everywhere: moving every control point by the same
d moves the whole loop by d, and a vertex between two control points moves by the blend of their displacements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch

from deepcurrents.data.augmentation import scale_loop
from deepcurrents.geometry.rotations import euler_rotation
from deepcurrents.user_mesh import arc_length_fractions

# Control points offered per loop: enough to bend a wrist or a neck into an oval, few enough to grab.
DEFAULT_CONTROL_POINTS = 8


@dataclass
class LoopEdit:
    """One loop's edit: a scale about the centroid in the loop's plane, a rotation (degrees about x, y, z,
    R = R_z R_y R_x) about the centroid, a translation, then the control-point displacements (n_control, 3)
    (last, so that a dragged handle sits exactly where the edited loop's control point goes)."""

    scale: float = 1.0
    rotate_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    control_offsets: np.ndarray = field(default_factory=lambda: np.zeros((DEFAULT_CONTROL_POINTS, 3)))

    def is_identity(self) -> bool:
        return (self.scale == 1.0 and not any(self.rotate_deg) and not any(self.translate)
                and not np.any(self.control_offsets))


def control_indices(n_vertices: int, n_control: int = DEFAULT_CONTROL_POINTS, loop: np.ndarray | None = None):
    """Indices (n_control,) of the loop vertices that serve as control points: evenly spaced in arc length when
    the loop is given, else in index. At most one per vertex."""
    n_control = min(n_control, n_vertices)
    targets = np.arange(n_control) / n_control
    if loop is None:
        return np.round(targets * n_vertices).astype(np.int64) % n_vertices
    s = arc_length_fractions(np.asarray(loop, np.float64))
    gap = np.abs(((s[None, :] - targets[:, None]) + 0.5) % 1.0 - 0.5)  # periodic distance in arc length
    return gap.argmin(1)


def hat_weights(loop: np.ndarray, controls: np.ndarray) -> np.ndarray:
    """W (b, k): the weight of control point j at vertex i, a periodic piecewise-linear hat in arc length,
    1 at control j and 0 at its neighbours; rows sum to 1. loop (b, 3), controls (k,) vertex indices."""
    s = arc_length_fractions(np.asarray(loop, np.float64))
    order = np.argsort(s[controls], kind="stable")
    sc = s[controls][order]
    k = len(sc)
    w = np.zeros((len(s), k))
    if k == 1:
        w[:, 0] = 1.0
        return w
    # the control interval [sc[j], sc[j+1]) (periodic) each vertex lies in, and its position within it
    j = (np.searchsorted(sc, s, side="right") - 1) % k
    nxt = (j + 1) % k
    span = (sc[nxt] - sc[j]) % 1.0
    t = ((s - sc[j]) % 1.0) / np.where(span > 0, span, 1.0)
    rows = np.arange(len(s))
    w[rows, order[j]] = 1.0 - t
    w[rows, order[nxt]] += t
    return w


def edit_loop(loop: np.ndarray, edit: LoopEdit, controls: np.ndarray | None = None) -> np.ndarray:
    """The edited loop (b, 3) float64; the identity edit returns the loop unchanged (a copy)."""
    p = np.asarray(loop, np.float64).copy()
    c = p.mean(0)
    if edit.scale != 1.0:
        p = scale_loop(torch.from_numpy(p), torch.tensor([edit.scale, edit.scale], dtype=torch.float64)).numpy()
    if any(edit.rotate_deg):
        r = euler_rotation(torch.tensor([math.radians(a) for a in edit.rotate_deg], dtype=torch.float64)).numpy()
        p = (p - c) @ r.T + c
    p = p + np.asarray(edit.translate, np.float64)
    offsets = np.asarray(edit.control_offsets, np.float64)
    if np.any(offsets):
        controls = control_indices(len(loop), len(offsets), np.asarray(loop)) if controls is None else controls
        p = p + hat_weights(np.asarray(loop, np.float64), controls) @ offsets[: len(controls)]
    return p


def direction_colors(n_segments: int) -> np.ndarray:
    """(n, 3) uint8 colours along a loop's segments in their order, blue at the first segment to red at the last:
    the loop's orientation (the direction α circulates, which fixes the side the surface's normal points to)."""
    t = np.linspace(0.0, 1.0, max(n_segments, 1))[:n_segments, None]
    blue, red = np.array([40, 90, 230.0]), np.array([230, 50, 40.0])
    return ((1 - t) * blue + t * red).astype(np.uint8)
