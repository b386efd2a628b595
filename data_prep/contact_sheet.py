"""Contact sheet: a grid of meshes with their boundary loops drawn, rendered headless (matplotlib Agg).

The renderer is a painter's algorithm over a 2D PolyCollection (orthographic camera), which is far faster
than mplot3d for thousands of triangles. Front faces are shaded gray-blue, back faces (the inside, seen
through the boundary openings) orange. Loops are thick where visible and dotted where the surface hides
them. Loop i has the same color in every panel, and a dot marks its start vertex and an arrow its
direction, so consistent loop indexing and orientation can be checked by eye.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection

FRONT_RGB = np.array([0.62, 0.70, 0.86])  # outside of the surface
BACK_RGB = np.array([0.95, 0.62, 0.30])  # inside of the surface, visible through the openings
AMBIENT = 0.35  # shading floor so faces at grazing angles stay visible
LOOP_COLORS = plt.get_cmap("tab10").colors
LOOP_HALF_WIDTH = 0.005  # half width of a drawn loop, in box units (the box is 1 wide)
LOOP_DEPTH_BIAS = 0.01  # loops are drawn over faces this much behind them (the faces they bound)
TILT_DEG = 20.0  # camera looks down this much from the horizontal, for some depth cue


def camera(V: np.ndarray, up: np.ndarray, view: np.ndarray | None = None) -> np.ndarray:
    """Camera rotation, rows: screen right, screen up, view direction (into the screen).

    The camera looks along ``view`` made horizontal (None: the mesh's thinnest horizontal direction,
    signed so its largest component is positive), tilted TILT_DEG downward. Screen coordinates are
    ``V @ R.T``; (right, up, view) is left-handed, as a screen is, so the image is not mirrored.
    """
    up = up / np.linalg.norm(up)
    if view is None:
        P = V - V.mean(axis=0)
        P_h = P - np.outer(P @ up, up)
        _, evecs = np.linalg.eigh(P_h.T @ P_h)  # ascending; the first is ~up (zero spread)
        depth = next(evecs[:, i] for i in range(3) if abs(evecs[:, i] @ up) < 0.9)
        depth = depth * np.sign(depth[np.argmax(np.abs(depth))])
    else:
        depth = np.asarray(view, dtype=np.float64)
    depth = depth - (depth @ up) * up
    depth /= np.linalg.norm(depth)
    right = np.cross(depth, up)
    t = np.deg2rad(TILT_DEG)
    return np.stack([right, np.cos(t) * up + np.sin(t) * depth, np.cos(t) * depth - np.sin(t) * up])


def draw_mesh(ax, V: np.ndarray, F: np.ndarray, loops: list[np.ndarray], R: np.ndarray, half: float = 0.5) -> None:
    """Draw one mesh (painter's algorithm) and its loops on a 2D axes, camera rotation R (3, 3)."""
    P = V @ R.T  # screen coordinates, depth in P[:, 2] (larger = farther)
    tri = P[F]
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])  # world normals (R is not proper)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    facing = -(n @ R[2])  # > 0: the face normal points toward the camera
    light = AMBIENT + (1 - AMBIENT) * np.abs(facing)
    colors = np.where(facing[:, None] > 0, FRONT_RGB, BACK_RGB) * light[:, None]
    tri4 = tri[:, [0, 1, 2, 2], :2]  # as (degenerate) quads, to share one collection with the loop quads
    polys, depth, fill = [tri4], [tri[:, :, 2].mean(axis=1)], [colors]
    # loop segments as thin quads sorted with the faces, so the surface hides their far side
    for i, loop in enumerate(loops):
        a, b = P[loop], P[np.roll(loop, -1)]
        d = b[:, :2] - a[:, :2]
        nrm = np.c_[-d[:, 1], d[:, 0]] / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
        w = LOOP_HALF_WIDTH * nrm
        polys.append(np.stack([a[:, :2] - w, b[:, :2] - w, b[:, :2] + w, a[:, :2] + w], axis=1))
        depth.append(np.minimum(a[:, 2], b[:, 2]) - LOOP_DEPTH_BIAS)
        fill.append(np.tile(LOOP_COLORS[i % len(LOOP_COLORS)], (len(loop), 1)))
    polys, depth, fill = np.concatenate(polys), np.concatenate(depth), np.concatenate(fill)
    order = np.argsort(-depth, kind="stable")  # far to near
    # edges in the face color: no antialiasing seams between neighboring triangles
    ax.add_collection(PolyCollection(polys[order], facecolors=fill[order], edgecolors=fill[order], linewidths=0.3))
    for i, loop in enumerate(loops):
        c = LOOP_COLORS[i % len(LOOP_COLORS)]
        q = P[np.append(loop, loop[0])]
        ax.plot(q[:, 0], q[:, 1], color=c, lw=0.8, ls=(0, (1, 2)), zorder=3)  # hidden parts: dotted
        ax.plot(q[0, 0], q[0, 1], "o", color=c, ms=4, mec="k", mew=0.5, zorder=4)
        k = max(1, len(loop) // 8)
        ax.annotate("", xy=q[k, :2], xytext=q[0, :2], zorder=4,
                    arrowprops={"arrowstyle": "->", "color": c, "lw": 1.2})
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def write_contact_sheet(
    path: Path,
    title: str,
    names: list[str],
    vertices: list[np.ndarray],
    faces: np.ndarray,
    loops: list[np.ndarray],
    up: np.ndarray,
    view: np.ndarray | None = None,
    max_meshes: int = 16,
    panel_inches: float = 2.6,
    dpi: int = 90,
) -> None:
    """Write a PNG grid of the first ``max_meshes`` meshes (one camera for all, from the first mesh)."""
    k = min(max_meshes, len(vertices))
    cols = int(np.ceil(np.sqrt(k)))
    rows = int(np.ceil(k / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(cols * panel_inches, rows * panel_inches + 0.6), squeeze=False)
    R = camera(vertices[0], np.asarray(up, dtype=np.float64), None if view is None else np.asarray(view, float))
    for ax in axes.ravel()[k:]:
        ax.axis("off")
    for ax, name, V in zip(axes.ravel(), names[:k], vertices[:k]):
        draw_mesh(ax, V, faces, loops, R)
        ax.set_title(name, fontsize=8)
    sizes = ", ".join(f"loop {i}: {len(l)}" for i, l in enumerate(loops))
    fig.suptitle(f"{title}  ({len(vertices)} meshes, showing {k}; box [-0.5, 0.5]; {sizes})", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
