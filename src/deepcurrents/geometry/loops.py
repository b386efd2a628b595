"""Boundary loops as handles, one vocabulary: a loop's frame, its blend with another, and its edits.

A loop is a closed polyline (b, 3), last vertex → first. Every tool that moves loops uses these:

    blend_loops(a, b, t)      vertex by vertex (1 − t)·a + t·b: the Figure 5 boundary axis, the viewer's slider,
                              a body blend, a shape space's interpolants (loop k of two meshes of a category is
                              the same anatomical boundary, vertex for vertex)
    edit_loop(loop, LoopEdit) scale in the loop's plane, turns about its own axes, a rotation, a shift and
                              control-point displacements: the viewer's per-loop controls and a body's seam edits
    scale_loop(points, s)     the in-plane rescaling of §5.3's augmentation, which a scale edit repeats (a shape
                              space has been trained on exactly these scalings of its loops)

Control points are `n_control` vertices spaced evenly in arc length; a displacement of control point k moves the
loop by a periodic hat function of arc length that is 1 at k and falls to 0 at its neighbours, so the hats sum to
1 everywhere: moving every control point by the same d moves the whole loop by d.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from deepcurrents.geometry.rotations import axis_rotation, euler_rotation

# Control points offered per loop: enough to bend a wrist or a neck into an oval, few enough to grab.
DEFAULT_CONTROL_POINTS = 8
# A vector shorter than this has no direction (a degenerate loop's normal or first spoke).
_TINY = 1e-300


def blend_loops(loops_a: Sequence, loops_b: Sequence, t: float) -> list:
    """[(1 − t)·a_i + t·b_i] for two lists of loops (arrays or tensors (b_i, 3), the same shapes): t = 0 is a, t = 1
    is b. `ValueError` naming the loop whose vertex counts differ (they are not the same boundary of two shapes)."""
    if len(loops_a) != len(loops_b):
        raise ValueError(f"{len(loops_a)} loops and {len(loops_b)} loops are not the same boundary of two shapes")
    out = []
    for i, (a, b) in enumerate(zip(loops_a, loops_b)):
        if tuple(a.shape) != tuple(b.shape):
            raise ValueError(f"loop {i}: {tuple(a.shape)} and {tuple(b.shape)} vertices do not correspond")
        out.append((1 - t) * a + t * b)
    return out


def loop_frame(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centroid (3,), unit normal (3,)) of a closed polyline (n, 3): the vertex mean and the direction of its
    vector area ½ Σ pᵢ × pᵢ₊₁ (about the centroid), right-handed with the loop's direction."""
    c = poly.mean(0)
    q = poly - c
    area = 0.5 * np.cross(q, np.roll(q, -1, axis=0)).sum(0)
    return c, area / max(float(np.linalg.norm(area)), _TINY)


def principal_axes(points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Centroid (3,) and principal directions (3, 3) of a loop's vertices (b, 3): rows e₁, e₂, e₃ by
    decreasing variance (PCA about the centroid)."""
    c = points.mean(0)
    _, _, vh = torch.linalg.svd(points - c, full_matrices=True)
    return c, vh


def scale_loop(points: torch.Tensor, factors: torch.Tensor) -> torch.Tensor:
    """The loop (b, 3) rescaled about its centroid by factors (2,) along its first two principal directions."""
    c, axes = principal_axes(points)
    s = torch.cat([factors.to(points), points.new_ones(1)])
    a = (points - c) @ axes.t()  # coordinates in the principal frame
    return c + (a * s) @ axes


def arc_length_fractions(loop: np.ndarray) -> np.ndarray:
    """Cumulative arc length of a closed polyline's vertices (n, 3) as fractions of its length: (n,), from 0."""
    seg = np.linalg.norm(np.diff(np.vstack([loop, loop[:1]]), axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / seg.sum()


@dataclass
class LoopEdit:
    """One loop's edit, applied in this order about the loop's centroid c:

    scale        in the loop's plane (its two principal directions, as the augmentation rescales loops)
    turn_deg     about the loop's normal (a wrist twisting, a neck turning)
    tilt_deg     about the axis from c to the loop's first vertex (a wrist bending)
    rotate_deg   Euler angles about x, y, z (R = R_z R_y R_x)
    translate    a shift (3,)
    control_offsets  (n_control, 3) displacements of the control points, last (so that a dragged handle sits
                 exactly where the edited loop's control point goes)
    """

    scale: float = 1.0
    rotate_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    control_offsets: np.ndarray = field(default_factory=lambda: np.zeros((DEFAULT_CONTROL_POINTS, 3)))
    turn_deg: float = 0.0
    tilt_deg: float = 0.0

    def is_identity(self) -> bool:
        return (self.scale == 1.0 and not any(self.rotate_deg) and not any(self.translate) and not self.turn_deg
                and not self.tilt_deg and not np.any(self.control_offsets))

    def rigid(self) -> LoopEdit:
        """The edit without its control-point displacements."""
        return LoopEdit(self.scale, self.rotate_deg, self.translate, np.zeros((0, 3)), self.turn_deg, self.tilt_deg)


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
    """The edited loop (b, 3) float64 (see `LoopEdit` for the order); the identity edit returns a copy. The turn
    and tilt axes are the unedited loop's (`loop_frame`); `controls`: the control vertices (default: evenly spaced
    in arc length)."""
    p = np.asarray(loop, np.float64).copy()
    c, normal = loop_frame(p)
    if edit.scale != 1.0:
        p = scale_loop(torch.from_numpy(p), torch.tensor([edit.scale, edit.scale], dtype=torch.float64)).numpy()
    if edit.turn_deg or edit.tilt_deg:
        spoke = np.asarray(loop, np.float64)[0] - c
        r = axis_rotation(spoke / max(float(np.linalg.norm(spoke)), _TINY), edit.tilt_deg) @ axis_rotation(
            normal, edit.turn_deg)
        p = (p - c) @ r.T + c
    if any(edit.rotate_deg):
        r = euler_rotation(torch.tensor([math.radians(a) for a in edit.rotate_deg], dtype=torch.float64)).numpy()
        p = (p - c) @ r.T + c
    p = p + np.asarray(edit.translate, np.float64)
    offsets = np.asarray(edit.control_offsets, np.float64)
    if np.any(offsets):
        controls = control_indices(len(loop), len(offsets), np.asarray(loop)) if controls is None else controls
        p = p + hat_weights(np.asarray(loop, np.float64), controls) @ offsets[: len(controls)]
    return p
