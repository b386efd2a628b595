"""Headless PNG renders of extracted surfaces and their boundary curves (matplotlib, Agg backend).

Faces are coloured by their oriented normal (RGB = (1 + n)/2), as the paper colours currents by local
orientation, and shaded by a headlight so that the shape reads in a still image.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from deepcurrents.geometry.mesh_ops import coarsened, face_normals
from deepcurrents.utils.atomic import save_figure_atomic

# Views (elevation, azimuth) in degrees: an oblique view, a side view and a top view.
DEFAULT_VIEWS = ((25, -60), (0, 0), (90, -90))
# matplotlib sorts polygons per draw; beyond this many faces a render takes tens of seconds, so a bigger mesh is
# drawn coarsened by vertex clustering (whole, at a few pixels' detail; a random subset of faces looks speckled).
MAX_RENDER_FACES = 60000
# Panel width / height of a to-scale (orthographic) render is the target's own, within these bounds, so that a
# standing body fills a tall panel and the panel titles still fit.
PANEL_ASPECT_RANGE = (0.45, 2.0)
# Line width (points) of a face's outline in its own colour: wide enough to hide seams, thin enough not to fatten.
EDGE_FILL_WIDTH = 0.6
# A to-scale render is one figure of a whole body: enough pixels to see a seam's ring at the wrist.
TO_SCALE_DPI = 150


def _face_colors(vertices: np.ndarray, faces: np.ndarray, view_dir: np.ndarray) -> np.ndarray:
    n = face_normals(vertices, faces)
    base = 0.5 * (1 + n)
    shade = 0.35 + 0.65 * np.abs(n @ view_dir)[:, None]
    return np.concatenate([np.clip(base * shade, 0, 1), np.ones((len(n), 1))], 1)


def _view_dir(elev: float, azim: float) -> np.ndarray:
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _closed(loop: np.ndarray) -> np.ndarray:
    """A loop's points (N, d) with the first repeated at the end, to draw it as a closed curve."""
    return np.concatenate([loop, loop[:1]])


def draw_surface(ax, vertices: np.ndarray, faces: np.ndarray, loops=(), view=(25, -60), lim: float = 1.0,
                 title: str | None = None, max_faces: int = MAX_RENDER_FACES) -> None:
    """Draw one mesh with its boundary loops into a 3-D matplotlib axis (at most `max_faces` faces: beyond that
    the mesh is coarsened by vertex clustering, `coarsened`)."""
    vertices, faces = coarsened(vertices, faces, max_faces)
    if len(faces):
        coll = Poly3DCollection(vertices[faces], facecolors=_face_colors(vertices, faces, _view_dir(*view)),
                                edgecolors="none", linewidths=0)
        ax.add_collection3d(coll)
    for loop in loops:
        lp = _closed(np.asarray(loop))
        ax.plot(lp[:, 0], lp[:, 1], lp[:, 2], color="black", lw=1.6)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(*view)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=9)


def _camera(view) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, up, towards the viewer), orthonormal, for a view (elevation, azimuth) in degrees as mplot3d's."""
    towards = _view_dir(*view)
    a = np.radians(view[1])
    right = np.array([-np.sin(a), np.cos(a), 0.0])
    return right, np.cross(towards, right), towards


def projected_extent(points: np.ndarray, view) -> np.ndarray:
    """(width, height) of points (N, 3) in the orthographic image plane of a view."""
    right, up, _ = _camera(view)
    uv = np.asarray(points, dtype=np.float64) @ np.stack([right, up], 1)
    return uv.max(0) - uv.min(0)


def draw_orthographic(ax, vertices: np.ndarray, faces: np.ndarray, loops=(), view=(0, -90), half=(1.0, 1.0),
                      title: str | None = None, max_faces: int = MAX_RENDER_FACES) -> None:
    """Draw one mesh and its loops to scale in a 2-D axis: an orthographic projection, faces painted far to near
    (the painter's algorithm: exact for the convex-ish parts of a body, never a mesh through itself), coloured
    as `draw_surface` colours them. half: the image plane's half-width and half-height around the origin."""
    right, up, towards = _camera(view)
    basis = np.stack([right, up], 1)
    vertices, faces = coarsened(vertices, faces, max_faces)
    if len(faces):
        faces = faces[np.argsort((vertices[faces] @ towards).mean(1))]
        colors = _face_colors(vertices, faces, towards)
        # Edges in the face's own colour close the hairline gaps antialiasing leaves between neighbours.
        ax.add_collection(PolyCollection((vertices[faces] @ basis), facecolors=colors, edgecolors=colors,
                                         linewidths=EDGE_FILL_WIDTH))
    for loop in loops:
        lp = _closed(np.asarray(loop) @ basis)
        ax.plot(lp[:, 0], lp[:, 1], color="black", lw=1.2)
    ax.set_xlim(-half[0], half[0])
    ax.set_ylim(-half[1], half[1])
    ax.set_aspect("equal")
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=9)


def save_figure(fig, path: str | Path, title: str = "", fontsize: int = 10) -> Path:
    """Title, lay out and write a figure to PNG (creating its folder), then close it. Returns the path."""
    if title:
        fig.suptitle(title, fontsize=fontsize)
    if fig.get_layout_engine() is None:  # a figure made with a layout (constrained) lays itself out
        fig.tight_layout()
    path = Path(path)
    save_figure_atomic(fig, path)
    plt.close(fig)
    return path


def render_surface(path: str | Path, vertices: np.ndarray, faces: np.ndarray, loops=(), title: str = "",
                   views=DEFAULT_VIEWS, lim: float | None = None, size: float = 4.0) -> Path:
    """Write a PNG with one panel per view of the surface (and its boundary curve). Returns the path."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if lim is None:
        pts = [vertices] + [np.asarray(lp) for lp in loops]
        pts = np.concatenate([p for p in pts if len(p)]) if any(len(p) for p in pts) else np.zeros((1, 3))
        lim = float(np.abs(pts).max()) * 1.05 + 1e-3
    vertices, faces = coarsened(vertices, faces, MAX_RENDER_FACES)  # once, not once per view
    fig = plt.figure(figsize=(size * len(views), size + 0.4), dpi=110)
    for i, view in enumerate(views):
        ax = fig.add_subplot(1, len(views), i + 1, projection="3d")
        draw_surface(ax, vertices, faces, loops, view, lim, f"elev {view[0]}°, azim {view[1]}°")
    return save_figure(fig, path, title, 11)


def render_comparison(path: str | Path, target: tuple, reconstruction: tuple, loops=(), title: str = "",
                      views=DEFAULT_VIEWS, lim: float | None = None, size: float = 3.6,
                      max_faces: int = MAX_RENDER_FACES, row_names=("target", "reconstruction"),
                      bottom_loops=None, to_scale: bool = False) -> Path:
    """A PNG with the target (top row) above a reconstruction (bottom row), one column per view.

    target, reconstruction: (vertices (V, 3), faces (F, 3)); both rows share the axis limits (framing the target,
    centred: parts of the reconstruction far outside the target are cut off by the frame) and Γ (`loops`), unless
    `bottom_loops` gives the bottom row curves of its own (a before/after edit of Γ). `to_scale`: orthographic
    panels shaped like the target's projection (`draw_orthographic`), so that a standing body fills a tall
    panel instead of a tenth of mplot3d's square; `size` is then the panel height and `lim` is not used.
    """
    rows = [(row_names[0], *target), (row_names[1], *reconstruction)]
    rows = [(name, np.asarray(v, dtype=np.float64).reshape(-1, 3), np.asarray(f, dtype=np.int64).reshape(-1, 3))
            for name, v, f in rows]
    # Frame the target (and Γ): centre its bounding box, so that small shapes fill the panels.
    ref = [rows[0][1]] + [np.asarray(lp, dtype=np.float64) for lp in loops if len(lp)]
    ref = np.concatenate([p for p in ref if len(p)]) if any(len(p) for p in ref) else np.zeros((1, 3))
    centre = 0.5 * (ref.min(0) + ref.max(0))
    if lim is None:
        lim = 0.5 * float((ref.max(0) - ref.min(0)).max()) * 1.1 + 1e-3
    # Each row labelled with its own face count, then coarsened once (not once per view) if it is too big to draw.
    rows = [(f"{name} ({len(f)} faces)", *coarsened(v - centre, f, max_faces)) for name, v, f in rows]
    row_loops = [[np.asarray(lp, dtype=np.float64) - centre for lp in group]
                 for group in (loops, loops if bottom_loops is None else bottom_loops)]
    if to_scale:
        halves = [0.55 * projected_extent(ref, view) + 1e-3 for view in views]
        widths = [float(np.clip(h[0] / h[1], *PANEL_ASPECT_RANGE)) for h in halves]
        fig = plt.figure(figsize=(size * sum(widths), 2 * size + 0.9), dpi=TO_SCALE_DPI,
                         layout="constrained")
        for sub, (name, v, f), lps in zip(fig.subfigures(2, 1), rows, row_loops):
            sub.suptitle(name, fontsize=9)
            for ax, view, half in zip(sub.subplots(1, len(views), width_ratios=widths, squeeze=False)[0], views,
                                      halves):
                draw_orthographic(ax, v, f, lps, view, half, None, max_faces)
        return save_figure(fig, path, title, 10)
    fig = plt.figure(figsize=(size * len(views), 2 * size + 0.6), dpi=110)
    for r, (name, v, f) in enumerate(rows):
        for i, view in enumerate(views):
            ax = fig.add_subplot(2, len(views), r * len(views) + i + 1, projection="3d")
            draw_surface(ax, v, f, row_loops[r], view, lim, name if i == 0 else None, max_faces)
    return save_figure(fig, path, title, 10)
