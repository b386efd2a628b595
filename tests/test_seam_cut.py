"""Seams cut along planes (data_prep.seam_cut) on a constructed cylinder whose two labels meet in a staircase of
quad edges, as Anny's bone groups do: the cut border is one loop in the plane fit to the staircase, as long as that
plane's section of the cylinder, on every "body" the same cut; too narrow a band or labels that do not meet are
refused with the seam named. Cut across a bone, the limb's border is the section of the plane perpendicular to the
bone, and of two sections of the trunk only the one round the bone is cut. At the mitre of a bent joint, the
border is the section through the joint at the bisector of the two bones."""

import numpy as np
import pytest
import trimesh

from data_prep.errors import DataPrepError
from data_prep.seam_cut import (
    ACROSS_CLEARANCE,
    SNAP,
    border_edges,
    cut_seam_across_bone,
    cut_seam_along_plane,
    cut_seam_at_mitre,
    fit_plane,
    is_one_loop,
)

# The cylinder: radius 1, N_AROUND quads around, N_ROWS rows of height ROW over z in [0, N_ROWS * ROW].
N_AROUND, N_ROWS, ROW = 32, 16, 0.25
TILT = 0.3  # the staircase follows z = MID + TILT x, so its plane is tilted and the cut crosses edges
# Columns where the staircase stands TOOTH_ROWS higher, on opposite sides so its plane stays level between the
# teeth and the rest: every part of the staircase is about 1.5 rows off the plane (one ring of faces is too few).
TEETH, TOOTH_ROWS = np.r_[4:12, 20:28], 3


def cylinder():
    """Vertices (V, 3), quad-pair faces (F, 3) outward, and labels (F,): 'a' above the staircase, 'b' below."""
    theta = 2 * np.pi * np.arange(N_AROUND) / N_AROUND
    z = ROW * np.arange(N_ROWS + 1)
    V = np.stack([np.tile(np.cos(theta), len(z)), np.tile(np.sin(theta), len(z)), np.repeat(z, N_AROUND)], 1)
    idx = np.arange(len(V)).reshape(len(z), N_AROUND)
    nxt = np.roll(idx, -1, axis=1)
    p, q, r, s = idx[:-1], nxt[:-1], nxt[1:], idx[1:]  # quad corners, counter-clockwise seen from outside
    F = np.stack([np.stack([p, q, r], -1), np.stack([p, r, s], -1)], 2).reshape(-1, 3)  # quad i = faces 2i, 2i+1
    row = np.repeat(np.arange(N_ROWS), N_AROUND)
    x = np.cos(theta + np.pi / N_AROUND)  # quad centre's x
    step = np.round((N_ROWS * ROW / 2 + TILT * x) / ROW)  # the first row of 'a' in each column
    step[TEETH] += TOOTH_ROWS
    step = np.tile(step, N_ROWS)
    labels = np.where(row >= step, "a", "b").repeat(2)
    return V, F, labels


def test_the_staircase_becomes_its_planes_section_on_every_body():
    V, F, labels = cylinder()
    old = border_edges(F, labels, "a", "b")
    assert is_one_loop(old)
    centre, normal = fit_plane(V[np.unique(old)])
    A = np.array([[1.2, 0.1, 0.0], [0.0, 0.9, 0.2], [0.1, 0.0, 1.4]])
    bodies = np.stack([V @ A.T + [0.5, 0.0, -1.0], V * 2.0])  # two "bodies" sharing the faces
    tV, tB, tF, tL, report = cut_seam_along_plane(V, bodies, F, labels, "a", "b")
    new = border_edges(tF, tL, "a", "b")
    assert is_one_loop(new)
    # every border vertex is on the plane, or (a vertex it was snapped to) within SNAP of an edge from it
    edge = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1).max()
    off = np.abs((tV[np.unique(new)] - centre) @ normal)
    added = np.unique(new)[np.unique(new) >= len(V)]
    assert len(added) > 0 and np.abs((tV[added] - centre) @ normal).max() < 1e-12
    assert off.max() <= SNAP * edge
    # as long as the plane's section of the (polygonal) cylinder, up to the snapped vertices; the staircase wasn't
    section = trimesh.Trimesh(V, F, process=False).section(normal, centre)
    assert abs(report["new_length"] / section.length - 1) < 0.02
    assert report["old_length"] > 1.3 * section.length  # teeth
    # the same surface, cut up, oriented outward; each label one piece on its side of the plane
    mesh = trimesh.Trimesh(tV, tF, process=False)
    assert abs(mesh.area - trimesh.Trimesh(V, F, process=False).area) < 1e-9
    radial = mesh.triangles_center[:, :2]
    assert (np.einsum("ij,ij->i", mesh.face_normals[:, :2], radial) > 0).all()
    side = (mesh.triangles_center - centre) @ normal
    assert ((side > 0) == (tL == "a")).all()
    for lab in "ab":
        part = trimesh.Trimesh(tV, tF[tL == lab], process=False)
        assert len(trimesh.graph.connected_components(part.face_adjacency, nodes=np.arange(len(part.faces)))) == 1
    # the other bodies: the same cut, at the same edge parameters (affine images stay affine images)
    assert tB.shape == (2, len(tV), 3)
    assert np.allclose(tB[0], tV @ A.T + [0.5, 0.0, -1.0], atol=1e-12) and np.allclose(tB[1], 2.0 * tV, atol=1e-12)


def test_a_band_too_narrow_for_the_staircase_is_refused_naming_the_seam():
    V, F, labels = cylinder()
    with pytest.raises(DataPrepError, match=r"seam a \| b.*rings"):
        cut_seam_along_plane(V, V[None], F, labels, "a", "b", rings=1)


def test_labels_that_do_not_meet_in_one_loop_are_refused():
    V, F, labels = cylinder()
    labels = labels.copy()
    labels[labels == "b"] = "c"
    with pytest.raises(DataPrepError, match=r"seam a \| b.*do not meet in one closed loop"):
        cut_seam_along_plane(V, V[None], F, labels, "a", "b")


# The bone of the across-the-bone tests: up the cylinder's axis, tilted so that the plane crosses edges at angles.
JOINT, TIP = np.array([0.0, 0.0, 0.0]), np.array([0.4, 0.0, 4.0])


def with_far_tube(V, F, labels, shift=(6.0, 0.0, 0.0)):
    """The cylinder and a copy of it moved by ``shift``, all labelled 'b' (the trunk): a trunk the plane also cuts
    far from the bone."""
    return (np.concatenate([V, V + shift]), np.concatenate([F, F + len(V)]),
            np.concatenate([labels, np.full(len(labels), "b")]))


def check_limb_ends_on_plane(V, F, labels, bodies, cut, centre, normal):
    """The cut's border is one loop of the plane (centre, normal) round the near tube (new vertices on it to 1e-12,
    snapped ones within SNAP of an edge), the limb 'a' is exactly the near tube's faces past it, the far tube is not
    cut, the loop is as long as the plane's section of the near tube, and area and bodies (V * 1.5 + y) are kept."""
    n_near = len(F) // 2
    old = border_edges(F, labels, "b", "a")
    tV, tB, tF, tL, report = cut
    edge = np.linalg.norm(V[old[:, 0]] - V[old[:, 1]], axis=1).mean()
    new = border_edges(tF, tL, "b", "a")
    assert is_one_loop(new)
    g = (tV - centre) @ normal
    added = np.unique(new)[np.unique(new) >= len(V)]
    assert len(added) > 0 and np.abs(g[added]).max() < 1e-12
    assert np.abs(g[np.unique(new)]).max() <= SNAP * edge
    # the limb is what lies past the plane on the near tube; the far tube is not cut and stays trunk
    mesh = trimesh.Trimesh(tV, tF, process=False)
    side = (mesh.triangles_center - centre) @ normal
    near = mesh.triangles_center[:, 0] < 3.0
    assert ((tL == "a") == (near & (side > 0))).all()
    assert (tF >= len(V)).any() and len(tF) - np.count_nonzero(near) == len(F) - n_near  # far tube: faces as before
    section = trimesh.Trimesh(V[: len(V) // 2], F[:n_near], process=False).section(normal, centre)
    assert abs(report["new_length"] / section.length - 1) < 0.02
    assert abs(mesh.area - trimesh.Trimesh(V, F, process=False).area) < 1e-9
    assert np.allclose(tB[0], tV * 1.5 + [0.0, 1.0, 0.0], atol=1e-12)
    return report


def test_across_the_bone_the_limb_ends_on_the_planes_section_round_the_bone():
    V, F, labels = with_far_tube(*cylinder())
    old = border_edges(F, labels, "b", "a")
    bodies = np.stack([V * 1.5 + [0.0, 1.0, 0.0]])
    cut = cut_seam_across_bone(V, bodies, F, labels, "b", "a", JOINT, TIP)
    normal = (TIP - JOINT) / np.linalg.norm(TIP - JOINT)
    edge = np.linalg.norm(V[old[:, 0]] - V[old[:, 1]], axis=1).mean()
    offset = ((V[np.unique(old)] - JOINT) @ normal).max() + ACROSS_CLEARANCE * edge
    report = check_limb_ends_on_plane(V, F, labels, bodies, cut, JOINT + offset * normal, normal)
    assert report["cut"] == "across" and report["old_length"] > 1.3 * report["new_length"]


# A bent joint on the cylinder: the upper bone from HEAD to the joint at mid-height, the lower one on to LOWER_TIP,
# bent ~17° in the x-z plane, so the mitre plane is tilted against both bones and also cuts the far tube.
HEAD, ELBOW, LOWER_TIP = np.array([0.3, 0.0, -2.0]), np.array([0.0, 0.0, 2.0]), np.array([-1.5, 0.0, 6.0])


def test_at_the_mitre_the_border_is_the_section_through_the_joint_at_the_bisector():
    V, F, labels = with_far_tube(*cylinder())
    bodies = np.stack([V * 1.5 + [0.0, 1.0, 0.0]])
    cut = cut_seam_at_mitre(V, bodies, F, labels, "b", "a", HEAD, ELBOW, LOWER_TIP)
    u = (ELBOW - HEAD) / np.linalg.norm(ELBOW - HEAD)
    d = (LOWER_TIP - ELBOW) / np.linalg.norm(LOWER_TIP - ELBOW)
    bisector = (u + d) / np.linalg.norm(u + d)
    assert abs(bisector @ u - bisector @ d) < 1e-12 and bisector @ u < np.cos(np.radians(8))  # tilted to both
    report = check_limb_ends_on_plane(V, F, labels, bodies, cut, ELBOW, bisector)
    assert report["cut"] == "mitre" and report["new_off_plane"] <= SNAP


def test_a_joint_bent_fully_back_or_a_bone_of_zero_length_is_refused_at_the_mitre():
    V, F, labels = cylinder()
    with pytest.raises(DataPrepError, match=r"seam b \| a.*bent fully back"):
        cut_seam_at_mitre(V, V[None], F, labels, "b", "a", HEAD, ELBOW, HEAD)
    with pytest.raises(DataPrepError, match=r"seam b \| a.*bone above the joint has zero length"):
        cut_seam_at_mitre(V, V[None], F, labels, "b", "a", ELBOW, ELBOW, LOWER_TIP)
    with pytest.raises(DataPrepError, match=r"seam b \| a.*bone below the joint has zero length"):
        cut_seam_at_mitre(V, V[None], F, labels, "b", "a", HEAD, ELBOW, ELBOW)


def test_a_plane_past_the_whole_limb_is_refused_naming_the_seam():
    V, F, labels = cylinder()
    with pytest.raises(DataPrepError, match=r"seam b \| a.*misses the two parts"):
        cut_seam_across_bone(V, V[None], F, labels, "b", "a", JOINT, TIP, clearance=40.0)
    V, F, labels = with_far_tube(V, F, labels, shift=(6.0, 0.0, 4.0))  # trunk that reaches past the limb's end
    with pytest.raises(DataPrepError, match=r"seam b \| a.*past the whole 'a'"):
        cut_seam_across_bone(V, V[None], F, labels, "b", "a", JOINT, TIP, clearance=10.0)


def test_a_bone_of_zero_length_is_refused():
    V, F, labels = cylinder()
    with pytest.raises(DataPrepError, match="zero length"):
        cut_seam_across_bone(V, V[None], F, labels, "b", "a", JOINT, JOINT)


def test_an_unknown_seam_cut_is_one_clear_error():
    from data_prep.sources.anny_source import load_anny

    with pytest.raises(DataPrepError, match="seam_cut must be one of"):
        load_anny(["arms"], 1, 0, "R", {}, 1.0, 1, seam_cut="planes")
