"""Seams cut along planes: a smooth loop where two labelled regions meet, instead of a staircase of mesh edges.

Where a part's label comes from the bone that skins a face most (Anny's trunk and limbs), the border between two
labels follows the mesh's quads: on Anny's coarse limbs that is a staircase whose loop is 14–24 % longer than the
planar curve it stands for and leaves that curve's plane by up to 18 mm at the shoulder. A current has to end
exactly on its loop, so every tooth is something the field must learn. :func:`cut_seams_along_planes` replaces
each such border by the section of the surface with the plane fit to it, within a band of faces around it: the
faces the plane crosses are split (new vertices on the crossed edges, at the same edge parameter on every body,
so all bodies keep one face array), and every face of the band takes the label of its side of the plane.

Shapes: template (V, 3) — the rest body that decides the planes and the cut; bodies (n, V, 3); faces (F, 3) int64;
labels (F,) str.
"""

from __future__ import annotations

import numpy as np

from data_prep.errors import DataPrepError
from deepcurrents.geometry.clip import split_mesh
from deepcurrents.geometry.mesh_ops import face_components

# Rings of faces around the old border that the plane may relabel: the old staircase strays one to two faces
# from the plane (Anny: up to 18 mm, one edge is 12-24 mm), so three rings hold the whole section with a margin.
BAND_RINGS = 3
# A vertex closer to the plane than this share of the band's mean edge length is put on it, so no cut leaves a
# sliver (edge parameters stay in [SNAP, 1 - SNAP] or the cut passes through the vertex).
SNAP = 0.2


def _edges(faces: np.ndarray) -> np.ndarray:
    """(3F, 2) sorted undirected edges of every face (with repeats)."""
    return np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)


def shared_edges(faces_x: np.ndarray, faces_y: np.ndarray) -> np.ndarray:
    """(k, 2) sorted edges that a face of ``faces_x`` and a face of ``faces_y`` have in common."""
    ex = {tuple(e) for e in _edges(faces_x).tolist()}
    ey = {tuple(e) for e in _edges(faces_y).tolist()}
    return np.array(sorted(ex & ey), dtype=np.int64).reshape(-1, 2)


def border_edges(faces: np.ndarray, labels: np.ndarray, a: str, b: str) -> np.ndarray:
    """(k, 2) edges with a face labelled ``a`` on one side and one labelled ``b`` on the other."""
    return shared_edges(faces[labels == a], faces[labels == b])


def fit_plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares plane of (k, 3) points: (centre (3,), unit normal (3,))."""
    centre = points.mean(axis=0)
    return centre, np.linalg.svd(points - centre)[2][2]


def face_rings(faces: np.ndarray, seed_vertices: np.ndarray, rings: int) -> np.ndarray:
    """(F,) bool: faces within ``rings`` rings of faces around the seed vertices."""
    near = np.zeros(int(faces.max()) + 1, dtype=bool)
    near[seed_vertices] = True
    band = np.zeros(len(faces), dtype=bool)
    for _ in range(rings):
        band = near[faces].any(axis=1)
        near[faces[band].ravel()] = True
    return band


def is_one_loop(edges: np.ndarray) -> bool:
    """True if the (k, 2) edges form one closed, simple loop (every vertex on exactly two edges, connected)."""
    if len(edges) < 3:
        return False
    verts, degree = np.unique(edges, return_counts=True)
    if (degree != 2).any():
        return False
    reached, frontier = {int(edges[0, 0])}, [int(edges[0, 0])]
    neighbours: dict[int, list[int]] = {}
    for i, j in edges.tolist():
        neighbours.setdefault(i, []).append(j)
        neighbours.setdefault(j, []).append(i)
    while frontier:
        for w in neighbours[frontier.pop()]:
            if w not in reached:
                reached.add(w)
                frontier.append(w)
    return len(reached) == len(verts)


def _components(faces: np.ndarray, labels: np.ndarray, label: str) -> int:
    mask = labels == label
    return int(np.unique(face_components(faces[mask])).size) if mask.any() else 0


def cut_seam_along_plane(template: np.ndarray, bodies: np.ndarray, faces: np.ndarray, labels: np.ndarray,
                         a: str, b: str, rings: int = BAND_RINGS
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
    """Replace the border of labels ``a`` and ``b`` by its plane's section of the surface (module docstring).

    Returns the template (V', 3), bodies (n, V', 3), faces (F', 3), labels (F',) and a report: the old and new
    border's vertex count, length on the template, and largest distance from the plane. Raises DataPrepError
    naming the seam when the labels do not meet in one loop, or the cut would not leave one loop and the two
    regions as connected as they were."""
    name = f"seam {a} | {b}"
    old = border_edges(faces, labels, a, b)
    if not is_one_loop(old):
        raise DataPrepError(name, f"the faces labelled {a!r} and {b!r} do not meet in one closed loop "
                                  f"({len(old)} shared edges)")
    seam_vertices = np.unique(old)
    centre, normal = fit_plane(template[seam_vertices])
    band = face_rings(faces, seam_vertices, rings) & np.isin(labels, [a, b])
    # the normal points into a: the side where a's band faces are on average
    a_faces = band & (labels == a)
    if (template[faces[a_faces]].mean(axis=1) - centre).dot(normal).mean() < 0:
        normal = -normal
    g = (template - centre) @ normal
    band_edges = _edges(faces[band])
    edge = float(np.linalg.norm(template[band_edges[:, 0]] - template[band_edges[:, 1]], axis=1).mean())
    g[np.abs(g) < SNAP * edge] = 0.0
    # only the band is split, so the plane must not cross an edge the band shares with the faces outside it
    outer = shared_edges(faces[band], faces[~band])
    if len(outer) and (g[outer[:, 0]] * g[outer[:, 1]] < 0).any():
        raise DataPrepError(name, f"the plane fit to the border leaves the {rings} rings of faces around it; "
                                  "prepare with source.seam_cut=quads")
    stacked = np.concatenate([template[None], bodies])
    new_v, band_faces, _, side, _ = split_mesh(stacked, faces[band], g, vertex_axis=1)
    new_faces = np.concatenate([faces[~band], band_faces])
    new_labels = np.concatenate([labels[~band], np.where(side > 0, a, b)]).astype(labels.dtype)
    new = border_edges(new_faces, new_labels, a, b)
    report = {"seam": f"{a}|{b}", "old_vertices": len(seam_vertices), "new_vertices": len(np.unique(new)),
              "old_length": _length(template, old), "new_length": _length(new_v[0], new),
              "old_off_plane": _off_plane(template, old, centre, normal),
              "new_off_plane": _off_plane(new_v[0], new, centre, normal)}
    if not is_one_loop(new):
        raise DataPrepError(name, f"the plane fit to the border does not cut the {rings} rings of faces around it "
                                  "in one loop; prepare with source.seam_cut=quads")
    for lab in (a, b):
        if _components(new_faces, new_labels, lab) != _components(faces, labels, lab):
            raise DataPrepError(name, f"cutting along the plane splits the {lab!r} faces into pieces; prepare with "
                                      "source.seam_cut=quads")
    return new_v[0], new_v[1:], new_faces, new_labels, report


def _length(V: np.ndarray, edges: np.ndarray) -> float:
    return float(np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1).sum())


def _off_plane(V: np.ndarray, edges: np.ndarray, centre: np.ndarray, normal: np.ndarray) -> float:
    return float(np.abs((V[np.unique(edges)] - centre) @ normal).max())


def cut_seams_along_planes(template: np.ndarray, bodies: np.ndarray, faces: np.ndarray, labels: np.ndarray,
                           seams: list[tuple[str, str]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
    """Every seam (a, b) in turn (:func:`cut_seam_along_plane`). Returns bodies (n, V', 3), faces (F', 3),
    labels (F',) and one report per seam. Cuts only add vertices (after the old ones), so a source vertex index below
    the template's vertex count still names that template vertex."""
    reports = []
    for a, b in seams:
        template, bodies, faces, labels, report = cut_seam_along_plane(template, bodies, faces, labels, a, b)
        reports.append(report)
    return bodies, faces, labels, reports
