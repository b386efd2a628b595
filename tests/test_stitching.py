"""Stitched parts: the seam table of parts cut from one mesh, and welding part meshes along
a shared polyline into one closed, manifold, consistently oriented surface with the expected Euler characteristic."""

import math

import numpy as np
import pytest

from deepcurrents.stitching.seams import SeamError, find_seams
from deepcurrents.stitching.weld import WeldError, border_loops, loop_gap, mesh_report, weld_parts


def ring_strip(rings: list[np.ndarray]) -> np.ndarray:
    """Faces (outward, counter-clockwise seen from outside) between consecutive rings of equal size n, listed
    bottom to top; ring r's vertex k has index r·n + k."""
    n = len(rings[0])
    faces = []
    for r in range(len(rings) - 1):
        for k in range(n):
            a, b = r * n + k, r * n + (k + 1) % n
            c, d = a + n, b + n
            faces += [[a, b, d], [a, d, c]]
    return np.array(faces, dtype=np.int64)


def circle(n: int, z: float, radius: float = 1.0, phase: float = 0.0) -> np.ndarray:
    t = phase + 2 * math.pi * np.arange(n) / n
    return np.stack([radius * np.cos(t), radius * np.sin(t), np.full(n, z)], 1)


def cylinder(n=24, heights=(-1.0, -0.5, 0.0, 0.5, 1.0)):
    rings = [circle(n, z) for z in heights]
    return np.concatenate(rings), ring_strip(rings)


def cut(vertices, faces, keep_vertex):
    """The faces whose vertices all pass `keep_vertex`, reindexed; (vertices, faces, source index of each)."""
    keep = keep_vertex[faces].all(1)
    used = np.unique(faces[keep])
    local = -np.ones(len(vertices), dtype=np.int64)
    local[used] = np.arange(len(used))
    return vertices[used], local[faces[keep]], used


def test_the_seam_table_of_a_cylinder_cut_in_two_is_its_middle_ring_run_both_ways():
    v, f = cylinder()
    z = v[:, 2]
    parts = {"bottom": cut(v, f, z <= 0.0), "top": cut(v, f, z >= 0.0)}
    loops = {name: [src[lp] for lp in border_loops(pf)] for name, (_, pf, src) in parts.items()}
    seams = find_seams(loops)
    assert len(seams) == 1  # the ends z = ±1 belong to one part each: not seams
    s = seams[0]
    middle = set(range(2 * 24, 3 * 24))  # ring 2 (z = 0) of the source
    assert set(s.source_vertices.tolist()) == middle and {s.part_a, s.part_b} == {"bottom", "top"}
    a, b = loops[s.part_a][s.loop_a], loops[s.part_b][s.loop_b]
    assert (a[s.correspondence[:, 0]] == b[s.correspondence[:, 1]]).all()  # the same source vertex
    # opposite directions: the successor of a vertex along a is its predecessor along b
    pos_b = {int(x): i for i, x in enumerate(b)}
    assert all(b[(pos_b[int(a[i])] - 1) % len(b)] == a[(i + 1) % len(a)] for i in range(len(a)))
    # an inside-out part runs along the seam the same way: refused
    flipped = dict(loops, top=[lp[::-1] for lp in loops["top"]])
    with pytest.raises(SeamError, match="same direction"):
        find_seams(flipped)
    top_middle = next(lp for lp in loops["top"] if set(lp.tolist()) == middle)
    with pytest.raises(SeamError, match="more than two parts"):
        find_seams({**loops, "third": [top_middle[::-1]]})


def test_welding_two_halves_of_a_cylinder_onto_a_finer_middle_polyline_gives_one_open_cylinder():
    # the halves end a little short of z = 0 (as extracted rims do) and the seam has more vertices than the rims
    lower = [circle(24, z) for z in (-1.0, -0.5, -0.04)]
    upper = [circle(24, z, phase=0.1) for z in (0.03, 0.5, 1.0)]
    parts = {"lower": (np.concatenate(lower), ring_strip(lower)), "upper": (np.concatenate(upper), ring_strip(upper))}
    seam = circle(37, 0.0, phase=0.05)
    welded = weld_parts(parts, {"middle": ("lower", "upper", seam)})
    rep = mesh_report(welded.vertices, welded.faces)
    assert rep["winding_consistent"] and rep["edge_manifold"] and rep["euler_characteristic"] == 0
    assert rep["border_edges"] == 2 * 24  # the two ends remain open, nothing else
    assert len(border_loops(welded.faces)) == 2
    gaps = welded.seam_gaps["middle"]  # the rims lie 0.04 below and 0.03 above the seam's plane; polygons of 24 and
    sag = 1 - math.cos(math.pi / 24)   # 37 vertices inscribed in one circle differ by at most the coarser one's sag
    assert 0.04 <= gaps["lower"] <= math.hypot(0.04, sag) and 0.03 <= gaps["upper"] <= math.hypot(0.03, sag)


def test_the_gap_of_two_loops_is_their_hausdorff_distance():
    from scipy.spatial import cKDTree

    def brute(a, b, k=2000):  # both curves sampled 2000 times per segment
        t = (np.arange(k) / k)[None, :, None]
        pa, pb = ((x[:, None] * (1 - t) + np.roll(x, -1, 0)[:, None] * t).reshape(-1, 3) for x in (a, b))
        return max(cKDTree(pb).query(pa)[0].max(), cKDTree(pa).query(pb)[0].max())

    a, b = circle(64, 0.0), circle(17, 0.0, phase=0.3)
    assert loop_gap(a, b) == pytest.approx(brute(a, b), rel=1e-3)
    assert loop_gap(a, circle(64, 0.25)) == pytest.approx(0.25, rel=1e-12)  # the same polygon, lifted


def sphere_halves(n=32, rings=8, gap=0.05):
    """Two caps of the unit sphere (pole + latitude rings), each stopping `gap` short of the equator."""
    halves = {}
    for name, sign in (("north", 1.0), ("south", -1.0)):
        lats = np.linspace(math.pi / 2 / rings, math.pi / 2 - gap, rings)  # polar angle from this pole
        ring_list = [circle(n, sign * math.cos(t), math.sin(t)) for t in lats]
        strip = ring_strip(ring_list)  # rings listed from the pole outwards
        pole = len(ring_list) * n
        fan = np.array([[pole, (k + 1) % n, k] for k in range(n)], dtype=np.int64)  # oriented like the strip
        faces = np.concatenate([strip, fan])
        verts = np.concatenate([*ring_list, [[0.0, 0.0, sign]]])
        tri = verts[faces[0]]
        if np.dot(np.cross(tri[1] - tri[0], tri[2] - tri[0]), tri.mean(0)) < 0:  # make the cap face outward
            faces = faces[:, ::-1].copy()
        halves[name] = (verts, faces)
    return halves


def test_welding_two_caps_onto_the_equator_closes_the_sphere():
    halves = sphere_halves()
    for v, f in halves.values():  # each cap is consistently oriented with one border loop
        rep = mesh_report(v, f)
        assert rep["winding_consistent"] and len(border_loops(f)) == 1
    welded = weld_parts(halves, {"equator": ("north", "south", circle(50, 0.0))})
    rep = mesh_report(welded.vertices, welded.faces)
    assert rep["watertight"] and rep["winding_consistent"] and rep["edge_manifold"]
    assert rep["euler_characteristic"] == 2 and rep["border_edges"] == 0
    import trimesh

    assert trimesh.Trimesh(welded.vertices, welded.faces, process=False).volume > 0  # outward: positive volume


def test_parts_that_cannot_be_welded_are_one_clear_error():
    halves = sphere_halves()
    bad = dict(halves, south=(halves["south"][0], halves["south"][1][:, ::-1]))  # inside out
    with pytest.raises(WeldError, match="same direction"):
        weld_parts(bad, {"equator": ("north", "south", circle(50, 0.0))})
    with pytest.raises(WeldError, match="no part named 'east'"):
        weld_parts(halves, {"equator": ("north", "east", circle(50, 0.0))})
    with pytest.raises(WeldError, match="both claim border"):
        weld_parts(halves, {"a": ("north", "south", circle(50, 0.0)), "b": ("north", "south", circle(40, 0.0))})


def test_the_prepared_parts_of_one_body_chain_wrist_elbow_shoulder_and_neck():
    """On the prepared Anny parts: hand ∩ forearm is the wrist, forearm ∩ arm the elbow, arm ∩ torso the shoulder,
    torso ∩ head the neck, each run both ways; the torso's other shoulder and hips have no part yet (no legs)."""
    from pathlib import Path

    from deepcurrents.stitching.seams import PREPARED_PARTS, body_seams

    root = Path(__file__).resolve().parents[1] / "data" / "prepared"
    if not all((root / c / "manifest.json").is_file() for c in PREPARED_PARTS):
        pytest.skip("data/prepared missing: run `python -m data_prep` (make prep)")
    loops, seams = body_seams(root, 0)
    pairs = {(s.part_a, s.part_b): len(s.source_vertices) for s in seams}
    assert pairs == {("hands", "forearms"): 20, ("forearms", "arms"): 24, ("arms", "torsos"): 36,
                     ("torsos", "heads"): 42}
    seam_loops = {(s.part_b, s.loop_b) for s in seams} | {(s.part_a, s.loop_a) for s in seams}
    open_torso = [k for k in range(len(loops["torsos"])) if ("torsos", k) not in seam_loops]
    assert sorted(len(loops["torsos"][k]) for k in open_torso) == [28, 28, 36]  # hips ×2, the left shoulder


def test_the_prepared_parts_of_one_body_weld_back_into_one_oriented_surface():
    """Hand, forearm, arm, torso and head of Anny body 0, taken back to its source frame and welded along their
    four seams: one consistently oriented, edge-manifold surface whose only border is the torso's three open loops
    (left shoulder, hips), χ = 1 + 0 + 0 − 3 + 1 = −1 (disk, two tubes, a five-holed sphere, a disk)."""
    from pathlib import Path

    from deepcurrents.stitching.seams import PREPARED_PARTS, prepared_body

    root = Path(__file__).resolve().parents[1] / "data" / "prepared"
    if not all((root / c / "manifest.json").is_file() for c in PREPARED_PARTS):
        pytest.skip("data/prepared missing: run `python -m data_prep` (make prep)")
    parts, seams, polylines = prepared_body(root, 0)
    for v, f in parts.values():
        assert mesh_report(v, f)["winding_consistent"]
    welded = weld_parts(parts, polylines)
    rep = mesh_report(welded.vertices, welded.faces)
    assert rep["winding_consistent"] and rep["edge_manifold"] and rep["euler_characteristic"] == -1
    assert sorted(len(lp) for lp in border_loops(welded.faces)) == [28, 28, 36]
    shared = sum(len(s.source_vertices) for s in seams)
    assert rep["vertices"] == sum(len(v) for v, _ in parts.values()) - shared  # each seam's vertices once
    assert max(g for gap in welded.seam_gaps.values() for g in gap.values()) < 1e-7  # cut from one mesh: no gap


def prepared_like(vertices, faces, src, seed):
    """The arrays of a part as data_prep writes them: its source points moved into a box of its own (a rotation,
    a centre and a scale of its own), its loops as local vertex indices, its harmonic weights."""
    from scipy.spatial.transform import Rotation

    from data_prep.harmonic import harmonic_weights

    rotation = Rotation.random(random_state=seed).as_matrix()
    center = vertices.mean(0)
    scale = 0.49 / float(np.abs((vertices - center) @ rotation.T).max())
    prepared = scale * (vertices - center) @ rotation.T
    loops = border_loops(faces)
    boundary = np.concatenate(loops)
    return {"vertices": prepared, "faces": faces, "loops": loops, "loop_vertices": boundary,
            "harmonic_weights": harmonic_weights(prepared, faces, boundary, "test part", "cotangent"),
            "source_vertex_index": src, "scale": scale, "rotation": rotation, "center": center}


def test_a_seam_edit_moves_both_sides_boundaries_exactly():
    """A cylinder cut in two, each half in a box of its own: the middle ring edited once in the body's frame (scaled
    1.3×, turned 20°, shifted) is handed to both halves in their own frames and loop orders; taken back, both are
    the edited ring vertex for vertex and the halves' other ends are untouched. Both halves deformed onto it (their
    harmonic weights) end on it exactly and weld into one open tube again."""
    from deepcurrents.geometry.loops import LoopEdit, edit_loop
    from deepcurrents.stitching.edit import deformed_part, edited_part_loops
    from deepcurrents.stitching.seams import to_source_frame

    v, f = cylinder(n=24, heights=(-1.0, -0.5, 0.0, 0.5, 1.0))
    z = v[:, 2]
    body = {name: prepared_like(*cut(v, f, keep), seed) for seed, (name, keep) in
            enumerate((("bottom", z <= 0.0), ("top", z >= 0.0)))}
    seam = find_seams({n: [a["source_vertex_index"][lp] for lp in a["loops"]] for n, a in body.items()})[0]
    ring = v[seam.source_vertices]  # the middle ring in the body's frame, in part a's order
    edited = edit_loop(ring, LoopEdit(scale=1.3, turn_deg=20.0, translate=(0.0, 0.0, 0.1)))
    assert np.allclose(edited[:, 2], 0.1) and np.allclose(np.linalg.norm(edited[:, :2], axis=1), 1.3)
    turn = np.degrees(np.arctan2(edited[:, 1], edited[:, 0]) - np.arctan2(ring[:, 1], ring[:, 0])) % 360
    assert np.allclose(np.minimum(turn, 360 - turn), 20.0)  # turned about the ring's axis
    loops = edited_part_loops(body, seam, edited)
    deformed = {}
    for part, k in ((seam.part_a, seam.loop_a), (seam.part_b, seam.loop_b)):
        arrays = body[part]
        source_ids = arrays["source_vertex_index"][arrays["loops"][k]]
        expected = edited[[int(np.nonzero(seam.source_vertices == s)[0][0]) for s in source_ids]]
        assert np.abs(to_source_frame(loops[part][k], arrays) - expected).max() < 1e-12  # in this part's order
        other = 1 - k
        assert np.abs(loops[part][other] - arrays["vertices"][arrays["loops"][other]]).max() == 0
        moved = to_source_frame(deformed_part(arrays, loops[part]), arrays)
        assert np.abs(moved[arrays["loops"][k]] - expected).max() < 1e-9  # the deformed border is the edit
        far_end = arrays["loops"][other]
        assert np.abs(moved[far_end] - v[arrays["source_vertex_index"][far_end]]).max() < 1e-9  # the far end stays
        deformed[part] = (moved, arrays["faces"])
    welded = weld_parts(deformed, {"middle": (seam.part_a, seam.part_b, edited)})
    rep = mesh_report(welded.vertices, welded.faces)
    assert rep["winding_consistent"] and rep["edge_manifold"] and rep["euler_characteristic"] == 0
    assert rep["border_edges"] == 2 * 24 and max(welded.seam_gaps["middle"].values()) < 1e-9


def test_a_part_is_cleaned_to_its_largest_piece_with_only_its_rims_open():
    """A cap with a face punched out of its middle and a stray triangle beside it: the stray piece is dropped, the
    punched hole closed by a fan oriented like the cap, the rim (nearest the equator loop) left open: one border,
    χ = 1, consistently oriented."""
    from deepcurrents.stitching.assembly import clean_part

    v, f = sphere_halves()["north"]
    pole_fan = len(f) - 5  # a face of the fan around the pole, far from the rim
    holed = np.delete(f, pole_fan, axis=0)
    speck = np.array([[0.0, 0.0, 2.0], [0.1, 0.0, 2.0], [0.0, 0.1, 2.0]])
    v2 = np.concatenate([v, speck])
    f2 = np.concatenate([holed, [[len(v), len(v) + 1, len(v) + 2]]])
    assert len(border_loops(f2)) == 3
    (cv, cf), done = clean_part(v2, f2, [circle(50, 0.0)])
    assert done == {"faces_dropped": 1, "holes_filled": 1, "largest_hole_vertices": 3, "flipped_to_follow_loops": False}
    rep = mesh_report(cv, cf)
    assert rep["winding_consistent"] and rep["edge_manifold"] and rep["euler_characteristic"] == 1
    (rim,) = border_loops(cf)
    assert np.allclose(np.linalg.norm(cv[rim][:, :2], axis=1), math.sin(math.pi / 2 - 0.05))  # the cap's last ring


def test_a_part_extracted_inside_out_is_turned_over_so_that_its_rim_runs_along_its_loop():
    """∂Σ = Γ fixes a part's orientation: each cap's loop is the equator run the way its outward rim runs; handed
    the cap inside out, clean_part turns it back (and leaves the right way round alone), and the two cleaned caps
    weld into the outward sphere."""
    from deepcurrents.stitching.assembly import clean_part
    from deepcurrents.stitching.weld import along

    halves = sphere_halves()
    equator = circle(50, 0.0)
    cleaned = {}
    for name, (v, f) in halves.items():
        (rim,) = border_loops(f)
        near = np.linalg.norm(v[rim][:, None] - equator[None], axis=2).argmin(1)
        loop = equator if along(v[rim], equator, near) > 0 else equator[::-1].copy()
        for faces, flips in ((f, False), (f[:, ::-1].copy(), True)):
            (cv, cf), done = clean_part(v, faces, [loop])
            assert done["flipped_to_follow_loops"] is flips
            assert {tuple(t) for t in cf.tolist()} == {tuple(t) for t in f.tolist()}  # the outward cap, face by face
        cleaned[name] = (cv, cf)
    welded = weld_parts(cleaned, {"equator": ("north", "south", equator)})
    import trimesh

    assert mesh_report(welded.vertices, welded.faces)["watertight"]
    assert trimesh.Trimesh(welded.vertices, welded.faces, process=False).volume > 0


def test_a_seam_interpolated_towards_another_body_takes_its_shape_not_its_pose():
    """Body b's seam is body a's ring scaled 1.2×, rotated and moved elsewhere: interpolating a towards b keeps a's
    centroid and orientation and scales the ring by 1 + 0.2 t (t = 0: a itself; t = 1: b's shape on a's place)."""
    from scipy.spatial.transform import Rotation

    from deepcurrents.stitching.edit import interpolate_loop

    a = circle(24, 0.3, radius=0.5)
    b = 1.2 * (a - a.mean(0)) @ Rotation.from_euler("xyz", [40, -20, 70], degrees=True).as_matrix().T + [3.0, 1, -2]
    assert np.abs(interpolate_loop(a, b, 0.0) - a).max() < 1e-12
    for t in (0.5, 1.0):
        c = interpolate_loop(a, b, t)
        assert np.allclose(c.mean(0), a.mean(0)) and np.allclose(c[:, 2], 0.3)
        assert np.allclose(c - a.mean(0), (1 + 0.2 * t) * (a - a.mean(0)))
    with pytest.raises(ValueError, match="not the same seam"):
        interpolate_loop(a, b[:-1], 0.5)
