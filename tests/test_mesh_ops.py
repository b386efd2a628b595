"""One home for mesh formulas and evaluation mode (issue 16): known answers for face normals, areas and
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
