"""One home for mesh formulas and evaluation mode: known answers for face normals, areas and
area-uniform samples, and the training flag restored even when an evaluation fails."""

import numpy as np
import pytest
import torch
import trimesh

from deepcurrents.geometry.mesh_ops import (
    face_areas,
    face_areas_torch,
    face_normals,
    mesh_area,
    sample_surface,
)
from deepcurrents.utils.modes import eval_mode, evaluates

TRIANGLE = np.array([[0.0, 0, 0], [2, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]])


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_normal_and_area_of_a_right_triangle_and_a_degenerate_face(dtype):
    v, f = TRIANGLE
    v = np.vstack([v, [[5, 5, 5]]]).astype(dtype)
    f = np.vstack([f, f[:, ::-1], [[3, 3, 3]]])
    n = face_normals(v, f, dtype=None)
    assert n.dtype == dtype
    np.testing.assert_array_equal(n, [[0, 0, 1], [0, 0, -1], [0, 0, 0]])  # right-handed; degenerate: 0, not NaN
    np.testing.assert_allclose(face_areas(v, f), [1.0, 1.0, 0.0])
    assert face_normals(v, f).dtype == np.float64  # the default computes in float64


def test_cube_area_and_agreement_with_trimesh_and_torch():
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    assert mesh_area(box.vertices, box.faces) == pytest.approx(2 * (2 + 3 + 6))
    assert mesh_area(box.vertices, np.zeros((0, 3), np.int64)) == 0.0
    sphere = trimesh.creation.icosphere(2)
    np.testing.assert_allclose(face_normals(sphere.vertices, sphere.faces), sphere.face_normals, atol=1e-12)
    np.testing.assert_allclose(face_areas_torch(torch.from_numpy(sphere.vertices), torch.from_numpy(sphere.faces)),
                               face_areas(sphere.vertices, sphere.faces), rtol=1e-14)


def test_samples_lie_on_their_faces_and_are_uniform_by_area():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [3, 0, 1], [0, 1, 1]])  # areas 0.5 and 1.5
    f = np.array([[0, 1, 2], [3, 4, 5]])
    y, face = sample_surface(v, f, 40000, seed=3)
    assert y.shape == (40000, 3) and abs((face == 1).mean() - 0.75) < 0.01
    first = y[face == 0]
    assert np.allclose(first[:, 2], 0) and (first[:, :2] >= 0).all() and (first[:, :2].sum(1) <= 1 + 1e-12).all()
    np.testing.assert_array_equal(sample_surface(v, f, 100, seed=3)[0], sample_surface(v, f, 100, seed=3)[0])


def test_eval_mode_restores_the_training_flag_even_after_an_error():
    net = torch.nn.Linear(2, 2)
    with eval_mode(net):
        assert not net.training
    assert net.training
    with pytest.raises(RuntimeError), eval_mode(net):
        raise RuntimeError("meshing failed")
    assert net.training
    net.eval()
    with eval_mode(net):
        pass
    assert not net.training  # a module already in eval mode stays there


def test_evaluates_decorator_finds_the_field_by_name():
    seen = []

    @evaluates("field")
    def evaluate(data, field, fail=False):
        seen.append(field.training)
        if fail:
            raise ValueError("no surface")
        return 1

    net = torch.nn.Linear(2, 2)
    assert evaluate(None, net) == 1 and evaluate(None, field=net) == 1
    with pytest.raises(ValueError):
        evaluate(None, net, fail=True)
    assert seen == [False, False, False] and net.training


class LinearField(torch.nn.Module):
    """f(x) = a·x: ∇f = a exactly."""

    def __init__(self):
        super().__init__()
        self.a = torch.nn.Parameter(torch.tensor([0.3, -0.2, 0.5], dtype=torch.float64))

    def forward(self, x, condition=None):
        return x @ self.a


def test_current_in_chunks_is_the_current_at_every_point():
    from deepcurrents.current import current_in_chunks
    from deepcurrents.geometry.biot_savart import biot_savart, loops_to_segments
    from deepcurrents.geometry.curves import circle

    seg = loops_to_segments(circle(32, radius=0.5)).double()
    x = torch.rand(1000, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0)) * 2 - 1
    field = LinearField()
    cs = current_in_chunks(field, x, lambda p: biot_savart(p, seg), None, chunk=300)  # 4 chunks, the last short
    alpha = biot_savart(x, seg)
    torch.testing.assert_close(cs.f, x @ field.a.detach(), rtol=0, atol=1e-15)
    torch.testing.assert_close(cs.grad_f, field.a.detach().expand(1000, 3), rtol=0, atol=1e-15)
    torch.testing.assert_close(cs.omega, field.a.detach() + alpha, rtol=0, atol=1e-15)
    assert not cs.omega.requires_grad
    code = torch.tensor([[2.0, 0.0]], dtype=torch.float64)  # a conditioned field gets (1, n, 3) points: f + c₀
    batched = current_in_chunks(lambda p, c: p @ field.a + c[:, :1], x, lambda p: alpha[: len(p)], code, chunk=1000)
    torch.testing.assert_close(batched.f, x @ field.a.detach() + 2.0, rtol=0, atol=1e-15)
    empty = current_in_chunks(field, x[:0], lambda p: biot_savart(p, seg), None)
    assert empty.f.shape == (0,) and empty.omega.shape == (0, 3)


def test_closest_points_on_a_triangle_are_the_orthogonal_projection_inside_and_the_nearest_edge_outside():
    from deepcurrents.geometry.mesh_ops import closest_points_on_mesh

    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    f = np.array([[0, 1, 2]])
    p = np.array([[0.2, 0.3, 0.5], [0.2, 0.3, -2.0], [2.0, 0.0, 0.0], [-1.0, -1.0, 1.0]])
    sqd, face, c = closest_points_on_mesh(p, v, f)
    expected = np.array([[0.2, 0.3, 0], [0.2, 0.3, 0], [1.0, 0, 0], [0.0, 0, 0]])
    assert np.allclose(c, expected) and (face == 0).all()
    assert np.allclose(sqd, ((p - expected) ** 2).sum(1))


def test_coarsening_keeps_a_sphere_whole_and_oriented():
    """A render of a big mesh draws it coarsened by vertex clustering: fewer faces, the same closed surface
    (area and enclosed volume of the unit sphere within a few per cent, every vertex near radius 1, outward
    orientation kept); a mesh under the budget comes back unchanged."""
    from deepcurrents.geometry.mesh_ops import coarsened

    s = trimesh.creation.icosphere(subdivisions=6)  # 81 920 faces
    for budget in (60_000, 5_000):
        v, f = coarsened(s.vertices, s.faces, budget)
        c = trimesh.Trimesh(v, f, process=False)
        assert 0.5 * budget < len(f) <= budget  # coarse enough, not far coarser than asked
        assert c.area == pytest.approx(4 * np.pi, rel=0.02) and c.volume == pytest.approx(4 / 3 * np.pi, rel=0.03)
        assert np.abs(np.linalg.norm(v, axis=1) - 1).max() < 0.01
        assert np.all(face_areas(v, f) > 0)  # no degenerate face survives
    same = coarsened(s.vertices, s.faces, len(s.faces))
    np.testing.assert_array_equal(same[1], s.faces)


def test_coarsening_a_plane_stays_in_the_plane():
    """Cluster means of points on z = 0 stay on it exactly; the sheet loses at most a rim of cells."""
    from deepcurrents.geometry.mesh_ops import cluster_vertices

    g = np.linspace(0, 1, 101)
    x, y = np.meshgrid(g, g, indexing="ij")
    v = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    idx = np.arange(101 * 101).reshape(101, 101)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    cv, cf = cluster_vertices(v, f, cell=0.05)
    assert np.all(cv[:, 2] == 0) and len(cf) < len(f) / 10
    n = trimesh.Trimesh(cv, cf, process=False).face_normals
    assert np.all(n[:, 2] > 0.99)  # every kept face keeps its upward orientation
    assert 0.9 < mesh_area(cv, cf) <= 1.0
