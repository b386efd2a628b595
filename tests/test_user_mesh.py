"""A user's own mesh brought into a category's frame (deepcurrents.user_mesh): known transforms recovered,
loops ordered, oriented and resampled, bad meshes refused with one line."""

import numpy as np
import pytest
import torch
import trimesh
from scipy.spatial.transform import Rotation

from deepcurrents.geometry.loops import arc_length_fractions
from deepcurrents.user_mesh import UserMeshError, prepare_user_mesh, resample_loop
from tests.test_shape_space import REPO, prepared_or_skip


def category(name="hands"):
    prepared_or_skip(name)
    from deepcurrents.data.prepared import PreparedCategory

    return PreparedCategory(REPO / "data" / "prepared", name)


def mean_mesh(cat, n):
    v = torch.stack([cat[i]["vertices"] for i in range(n)]).double().mean(0).numpy()
    return v, cat[0]["faces"].numpy()


def moved(v, scale=37.0, angles=(40, -70, 120), shift=(100.0, -20.0, 5.0)):
    r = Rotation.from_euler("xyz", angles, degrees=True).as_matrix()
    return scale * v @ r.T + np.asarray(shift)


def test_a_moved_remeshed_mean_hand_is_brought_back_exactly(tmp_path):
    cat = category()
    v, f = mean_mesh(cat, 4)
    v2, f2 = trimesh.remesh.subdivide(v, f)  # another vertex count and triangulation; originals come first
    path = tmp_path / "scan.ply"
    trimesh.Trimesh(moved(v2), f2, process=False).export(path)
    item, sim, err = prepare_user_mesh(path, cat, 4)
    assert err < 1e-3 and sim.scale == pytest.approx(1 / 37, rel=1e-3)  # areas matched: the mean's own size
    back = item["vertices"].double().numpy()[: len(v)]
    assert np.abs(back - v).max() < 2e-3
    assert len(item["vertices"]) == len(v2) and len(item["encoder_loops"][0]) == cat.loop_sizes[0]
    # the encoder loop is the mean loop: resampled at its own arc-length positions on the subdivided loop
    ref_loop = v[cat[0]["loops"][0].numpy()]
    assert np.abs(item["encoder_loops"][0].double().numpy() - ref_loop).max() < 2e-3
    # units given: the scale is units × the category's own scale, whatever the mesh's area
    _, sim2, _ = prepare_user_mesh(path, cat, 4, units_to_source=1 / (37 * cat.manifest["scale"]))
    assert sim2.scale == pytest.approx(1 / 37, rel=1e-12)
    with pytest.raises(UserMeshError, match="units_to_source"):
        prepare_user_mesh(path, cat, 4, units_to_source=-1.0)


def test_flipped_faces_and_shuffled_torso_loops_come_out_in_the_categorys_order_and_orientation(tmp_path):
    cat = category("torsos")
    v, f = mean_mesh(cat, 3)
    perm = np.random.default_rng(0).permutation(len(v))  # vertex order shuffled: loops found in another order
    inv = np.argsort(perm)
    path = tmp_path / "torso.ply"
    trimesh.Trimesh(moved(v[perm], 2.0, (10, 5, -15), (0.3, 0, 0)), inv[f][:, ::-1], process=False).export(path)
    item, _, err = prepare_user_mesh(path, cat, 3)
    assert err < 1e-3
    ref_loops = [v[lp.numpy()] for lp in cat[0]["loops"]]
    got = item["vertices"].double().numpy()
    for lp, ref in zip(item["loops"], ref_loops):
        assert np.linalg.norm(got[lp.numpy()].mean(0) - ref.mean(0)) < 2e-3
    # faces flipped back: normals agree with the mean mesh's at corresponding vertices
    fn = trimesh.Trimesh(got, item["faces"].numpy(), process=False).vertex_normals[inv]
    ref_n = trimesh.Trimesh(v, f, process=False).vertex_normals
    assert float((fn * ref_n).sum(1).mean()) > 0.99
    for enc, ref in zip(item["encoder_loops"], ref_loops):
        assert np.abs(enc.double().numpy() - ref).max() < 2e-3  # same vertices, same start, same direction


def test_resample_loop_follows_the_given_arc_length_positions_from_the_nearest_point_in_the_same_direction():
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    circle = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], 1)
    out = resample_loop(circle, np.arange(10) / 10, np.array([0.0, 1.0, 0.0]))
    assert out.shape == (10, 3) and np.allclose(out[0], [0, 1, 0], atol=1e-12)
    steps = np.linalg.norm(np.diff(np.vstack([out, out[:1]]), axis=0), axis=1)
    assert np.allclose(steps, steps[0], rtol=1e-9)
    assert np.cross(out[0], out[1])[2] > 0  # counter-clockwise, like the input
    uneven = circle[[0, 3, 4, 10, 22, 30]]  # a loop's own fractions give its own vertices back
    assert np.allclose(resample_loop(uneven, arc_length_fractions(uneven), uneven[0]), uneven, atol=1e-12)


def test_bad_meshes_are_one_clear_line(tmp_path):
    cat = category()
    sphere = tmp_path / "sphere.ply"
    trimesh.creation.icosphere(2).export(sphere)
    tube = tmp_path / "tube.ply"
    c = trimesh.creation.cylinder(0.1, 0.3, sections=16)
    trimesh.Trimesh(c.vertices, c.faces[np.abs(c.face_normals[:, 2]) < 0.5]).export(tube)
    fin = tmp_path / "fin.ply"
    trimesh.Trimesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]]),
                    np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]), process=False).export(fin)
    twisted = tmp_path / "twisted.ply"
    trimesh.Trimesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]]), np.array([[0, 1, 2], [1, 2, 3]]),
                    process=False).export(twisted)
    garbage = tmp_path / "garbage.ply"
    garbage.write_text("not a mesh")
    for path, match in ((sphere, "closed"), (tube, "2 boundary loops but every hands mesh has 1"),
                        (fin, "non-manifold"), (twisted, "not consistently oriented"),
                        (garbage, "not a readable mesh"), (tmp_path / "none.ply", "no such file")):
        with pytest.raises(UserMeshError, match=match):
            prepare_user_mesh(path, cat, 4)
