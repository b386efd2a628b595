"""Seams cut along planes: a smooth loop where two labelled regions meet, instead of a staircase of mesh edges.

Where a part's label comes from the bone that skins a face most (Anny's trunk and limbs), the border between two
labels follows the mesh's quads: on Anny's coarse limbs that is a staircase whose loop is longer than the planar
curve it stands for and strays from that curve's plane. A current has to end exactly on its loop, so every tooth is
something the field must learn. :func:`cut_seam_along_plane` replaces each such border by the section of the surface
with the plane fit to it, within a band of faces around it: the faces the plane crosses are split (new vertices on
the crossed edges, at the same edge parameter on every body, so all bodies keep one face array), and every face of
the band takes the label of its side of the plane.

Where a limb leaves the trunk the bone-group border is also oblique: Anny's shoulder01 bone gives the deltoid cap to
the arm, so the arm's opening at the shoulder is a long slit along the arm, longer than the arm's girth, and a
reconstruction hangs sheets past it. :func:`cut_seam_across_bone` cuts such a seam with the plane perpendicular to
the limb's bone instead, just past the old border's most distal vertex (the armpit, the groin): the limb becomes a
tube with a round opening, and what it loses goes to the trunk. A bent joint (Anny's elbow, bent at rest) has no
bone to cut across that suits both parts: :func:`cut_seam_at_mitre` cuts it with the plane through the joint at the
bisector of the two bones, which meets each at half the bend.

Shapes: template (V, 3) — the rest body that decides the planes and the cut; bodies (n, V, 3); faces (F, 3) int64;
labels (F,) str.
"""

from __future__ import annotations

import numpy as np

from data_prep.errors import DataPrepError
from deepcurrents.geometry.clip import split_mesh
from deepcurrents.geometry.mesh_ops import face_components

# Rings of faces around the old border that the plane may relabel: the old staircase strays one to two faces
# from the plane, so three rings hold the whole section with a margin.
BAND_RINGS = 3
# A vertex closer to the plane than this share of the band's mean edge length is put on it, so no cut leaves a
# sliver (edge parameters stay in [SNAP, 1 - SNAP] or the cut passes through the vertex).
SNAP = 0.2
# How far (in edges of the old border) the across-the-bone plane stands past the old border's most distal vertex.
# At that vertex (the armpit) the plane's section still runs into the trunk's flank and the limb's and the
# flank's sections join into one long loop; one edge further they are apart (on Anny's rest body).
ACROSS_CLEARANCE = 1.0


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


def _old_border(faces: np.ndarray, labels: np.ndarray, a: str, b: str, name: str) -> np.ndarray:
    """(k, 2) border edges of labels a and b, else DataPrepError naming the seam: they must meet in one loop."""
    old = border_edges(faces, labels, a, b)
    if not is_one_loop(old):
        raise DataPrepError(name, f"the faces labelled {a!r} and {b!r} do not meet in one closed loop "
                                  f"({len(old)} shared edges)")
    return old


def _crosses_outside(faces: np.ndarray, band: np.ndarray, g: np.ndarray) -> bool:
    """True if g = 0 crosses an edge the band's faces share with the faces outside it (only the band is split)."""
    outer = shared_edges(faces[band], faces[~band])
    return bool(len(outer) and (g[outer[:, 0]] * g[outer[:, 1]] < 0).any())


def _split_band(template: np.ndarray, bodies: np.ndarray, faces: np.ndarray, band: np.ndarray, g: np.ndarray):
    """Split the band's faces along g = 0 on the template and every body at once (same edge parameters). Returns
    the vertices (1 + n, V', 3), template first; faces (F', 3), the faces outside the band first, then the band's
    pieces; and per piece its band face (index into faces[band]) and side (+1 / -1)."""
    stacked = np.concatenate([template[None], bodies])
    new_v, band_faces, parent, side, _ = split_mesh(stacked, faces[band], g, vertex_axis=1)
    return new_v, np.concatenate([faces[~band], band_faces]), parent, side


def _report(kind: str, a: str, b: str, old_v: np.ndarray, old: np.ndarray, new_v: np.ndarray, new: np.ndarray,
            centre: np.ndarray, normal: np.ndarray) -> dict:
    """The old and new border's vertex count, length and largest distance from the cut's plane (template)."""
    return {"seam": f"{a}|{b}", "cut": kind, "old_vertices": len(np.unique(old)), "new_vertices": len(np.unique(new)),
            "old_length": _length(old_v, old), "new_length": _length(new_v, new),
            "old_off_plane": _off_plane(old_v, old, centre, normal),
            "new_off_plane": _off_plane(new_v, new, centre, normal)}


def _check_cut(name: str, how: str, fallback: str, faces, labels, new_faces, new_labels, a: str, b: str) -> None:
    """DataPrepError naming the seam unless a and b meet in one loop after the cut and each is as connected as
    before; ``how`` says what was cut (for the message), ``fallback`` the seam_cut to prepare with instead."""
    if not is_one_loop(border_edges(new_faces, new_labels, a, b)):
        raise DataPrepError(name, f"{how} does not leave {a!r} and {b!r} meeting in one loop; prepare with "
                                  f"source.seam_cut={fallback}")
    for lab in (a, b):
        if _components(new_faces, new_labels, lab) != _components(faces, labels, lab):
            raise DataPrepError(name, f"{how} splits the {lab!r} faces into pieces; prepare with "
                                      f"source.seam_cut={fallback}")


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
    old = _old_border(faces, labels, a, b, name)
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
    if _crosses_outside(faces, band, g):
        raise DataPrepError(name, f"the plane fit to the border leaves the {rings} rings of faces around it; "
                                  "prepare with source.seam_cut=quads")
    new_v, new_faces, _, side = _split_band(template, bodies, faces, band, g)
    new_labels = np.concatenate([labels[~band], np.where(side > 0, a, b)]).astype(labels.dtype)
    _check_cut(name, f"cutting the {rings} rings of faces round the border along its plane", "quads",
               faces, labels, new_faces, new_labels, a, b)
    report = _report("plane", a, b, template, old, new_v[0], border_edges(new_faces, new_labels, a, b), centre,
                     normal)
    return new_v[0], new_v[1:], new_faces, new_labels, report


def _length(V: np.ndarray, edges: np.ndarray) -> float:
    return float(np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1).sum())


def _off_plane(V: np.ndarray, edges: np.ndarray, centre: np.ndarray, normal: np.ndarray) -> float:
    return float(np.abs((V[np.unique(edges)] - centre) @ normal).max())


def cut_seam_across_bone(template: np.ndarray, bodies: np.ndarray, faces: np.ndarray, labels: np.ndarray,
                         trunk: str, limb: str, joint: np.ndarray, tip: np.ndarray,
                         clearance: float = ACROSS_CLEARANCE
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
    """Move the border of ``trunk`` and ``limb`` onto the plane perpendicular to the limb's bone (module docstring).

    The bone runs from ``joint`` (3,) (the shoulder or hip, on the template) to ``tip`` (3,) (the elbow or knee).
    The plane stands ``clearance`` mean edges of the old border past its most distal vertex along the bone. Of the
    plane's sections of the trunk and limb faces, the one nearest the bone is cut (its faces split as in
    :func:`cut_seam_along_plane`); the limb is then what that loop separates on the tip's side, the rest is trunk.
    Returns the template (V', 3), bodies (n, V', 3), faces (F', 3), labels (F',) and a report as
    :func:`cut_seam_along_plane` gives. Raises DataPrepError naming the seam when the section nearest the bone does
    not stay on the two parts, or the cut would not leave one loop, the two parts in one piece each, and the limb
    with the neighbours it had."""
    name = f"seam {trunk} | {limb}"
    old = _old_border(faces, labels, trunk, limb, name)
    normal = _unit(np.asarray(tip, dtype=np.float64) - joint, name, "the bone to cut across")  # into the limb
    offset = float(((template[np.unique(old)] - joint) @ normal).max()) + clearance * _mean_edge(template, old)
    return _cut_nearest_section(template, bodies, faces, labels, trunk, limb, old, joint + offset * normal, normal,
                                "across", "the plane across the bone")


def cut_seam_at_mitre(template: np.ndarray, bodies: np.ndarray, faces: np.ndarray, labels: np.ndarray,
                      upper: str, lower: str, head: np.ndarray, joint: np.ndarray, tip: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
    """Move the border of ``upper`` and ``lower`` onto the mitre plane of a bent joint (module docstring).

    The upper bone runs from ``head`` (3,) to ``joint`` (3,) (shoulder to elbow, on the template), the lower one
    from ``joint`` to ``tip`` (3,) (elbow to wrist). The plane passes through the joint, its normal the bisector of
    the two bones' directions, so it meets both at the same angle (half the bend): each part ends in an opening as
    oblique to its own bone as to the other's. The rest is as :func:`cut_seam_across_bone` with ``upper`` in the
    trunk's place and ``lower`` in the limb's. Raises DataPrepError naming the seam for a zero-length bone or a
    joint bent fully back (no bisector), and as :func:`cut_seam_across_bone` does."""
    name = f"seam {upper} | {lower}"
    old = _old_border(faces, labels, upper, lower, name)
    joint = np.asarray(joint, dtype=np.float64)
    u = _unit(joint - head, name, "the bone above the joint")
    d = _unit(np.asarray(tip, dtype=np.float64) - joint, name, "the bone below the joint")
    if not np.linalg.norm(u + d) > 0:
        raise DataPrepError(name, "the joint is bent fully back: its two bones have no bisector")
    normal = (u + d) / np.linalg.norm(u + d)
    return _cut_nearest_section(template, bodies, faces, labels, upper, lower, old, joint, normal,
                                "mitre", "the mitre plane")


def _unit(v: np.ndarray, name: str, what: str) -> np.ndarray:
    """v / |v|, else DataPrepError naming the seam: ``what`` has zero length."""
    norm = float(np.linalg.norm(v))
    if not norm > 0:
        raise DataPrepError(name, f"{what} has zero length")
    return v / norm


def _mean_edge(V: np.ndarray, edges: np.ndarray) -> float:
    return float(np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1).mean())


def _cut_nearest_section(template, bodies, faces, labels, trunk: str, limb: str, old: np.ndarray,
                         centre: np.ndarray, normal: np.ndarray, kind: str, what: str):
    """Cut the section of the trunk and limb faces by the plane (centre (3,), unit normal (3,) into the limb) that
    lies nearest the plane's centre line; the limb is what that loop separates on the normal's side that holds the
    limb's most distal face, the rest of both is trunk. Returns as :func:`cut_seam_across_bone`; ``kind`` names the
    cut in the report, ``what`` the plane in the errors."""
    name = f"seam {trunk} | {limb}"
    edge = _mean_edge(template, old)
    g = (template - centre) @ normal
    g[np.abs(g) < SNAP * edge] = 0.0
    region = np.isin(labels, [trunk, limb])
    sign = np.sign(g)[faces]
    touched = np.nonzero(region & (((sign > 0).any(1) & (sign < 0).any(1)) | (sign == 0).any(1)))[0]
    if len(touched) == 0:
        raise DataPrepError(name, f"{what} misses the two parts")
    # one section per component of the faces it touches: take the one nearest the bone's axis
    comp = face_components(faces[touched])
    centroids = template[faces[touched]].mean(axis=1)
    radial = centroids - centre - np.outer((centroids - centre) @ normal, normal)
    spread = np.bincount(comp, np.linalg.norm(radial, axis=1)) / np.bincount(comp)
    band = np.zeros(len(faces), dtype=bool)
    band[touched[comp == np.argmin(spread)]] = True
    if _crosses_outside(faces, band, g):
        raise DataPrepError(name, f"{what} leaves the {trunk!r} and {limb!r} faces")
    new_v, new_faces, parent, side = _split_band(template, bodies, faces, band, g)
    cut_labels = np.concatenate([labels[~band], labels[band][parent]])
    new_region = np.concatenate([region[~band], np.ones(len(parent), dtype=bool)])
    new_side = np.concatenate([np.sign(g[faces[~band]].sum(axis=1)), side])
    # the limb: the faces on the tip's side that reach its most distal face without crossing the plane
    ahead = np.nonzero(new_region & (new_side > 0))[0]
    limb_faces = np.nonzero(cut_labels == limb)[0]
    seed = limb_faces[np.argmax((new_v[0][new_faces[limb_faces]].mean(axis=1) - centre) @ normal)]
    if new_side[seed] <= 0:
        raise DataPrepError(name, f"{what} lies past the whole {limb!r}")
    pieces = face_components(new_faces[ahead])
    new_labels = np.where(new_region, trunk, cut_labels).astype(labels.dtype)
    new_labels[ahead[pieces == pieces[np.searchsorted(ahead, seed)]]] = limb
    how = f"cutting along {what}"
    _check_cut(name, how, "plane", faces, labels, new_faces, new_labels, trunk, limb)
    if _neighbours(new_faces, new_labels, limb) != _neighbours(faces, labels, limb):
        raise DataPrepError(name, f"{how}, {limb!r} would reach other parts than before; prepare with "
                                  "source.seam_cut=plane")
    report = _report(kind, trunk, limb, template, old, new_v[0], border_edges(new_faces, new_labels, trunk, limb),
                     centre, normal)
    return new_v[0], new_v[1:], new_faces, new_labels, report


def _neighbours(faces: np.ndarray, labels: np.ndarray, label: str) -> set[str]:
    """The labels of the faces that share an edge with a face labelled ``label``."""
    mine = {tuple(e) for e in _edges(faces[labels == label]).tolist()}
    others = labels != label
    edges = _edges(faces[others])
    owner = np.tile(labels[others], 3)
    return {str(owner[i]) for i, e in enumerate(edges.tolist()) if tuple(e) in mine}


def cut_seams(template: np.ndarray, bodies: np.ndarray, faces: np.ndarray, labels: np.ndarray,
              seams: list[tuple[str, str, tuple | None]]
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
    """Every seam (a, b, cut) in turn: along its plane (:func:`cut_seam_along_plane`) when cut is None; across the
    bone (:func:`cut_seam_across_bone`, a the trunk, b the limb) when cut is ("across", joint (3,), tip (3,)); at the
    mitre of a bent joint (:func:`cut_seam_at_mitre`, a above, b below) when cut is ("mitre", head, joint, tip).
    Returns bodies (n, V', 3), faces (F', 3), labels (F',) and one report per seam. Cuts only add vertices (after
    the old ones), so a source vertex index below the template's vertex count still names that template vertex."""
    cuts = {"across": cut_seam_across_bone, "mitre": cut_seam_at_mitre}
    reports = []
    for a, b, cut in seams:
        if cut is None:
            template, bodies, faces, labels, report = cut_seam_along_plane(template, bodies, faces, labels, a, b)
        else:
            template, bodies, faces, labels, report = cuts[cut[0]](template, bodies, faces, labels, a, b, *cut[1:])
        reports.append(report)
    return bodies, faces, labels, reports
