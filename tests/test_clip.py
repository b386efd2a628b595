"""Clipping and splitting a mesh by a scalar field: exact areas on a plane, orientation and connectivity kept."""

import numpy as np
import trimesh

from deepcurrents.geometry.clip import clip_mesh, split_mesh


def _grid(n=40):
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n), indexing="ij")
    v = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], 1)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return v, f


def test_half_plane_clip_is_exact_and_keeps_orientation():
    v, f = _grid()
    g = 0.3 - v[:, 0] + 0.2 * v[:, 1]  # a linear field: its zero set is cut exactly
    cv, cf, (cg,) = clip_mesh(v, f, g, (g,))
    m = trimesh.Trimesh(cv, cf, process=False)
    # Area of {x ≤ 0.3 + 0.2y} in [-1,1]²: ∫(0.3 + 0.2y + 1) dy over [-1, 1] = 2.6
    assert abs(m.area - 2.6) < 1e-9
    assert (cg >= -1e-12).all()
    assert (m.face_normals[:, 2] > 0).all()  # every face still faces +z like the input
    assert len(trimesh.graph.connected_components(m.face_adjacency, nodes=np.arange(len(cf)))) == 1


def test_disk_clip_converges_to_pi_r2():
    v, f = _grid(81)
    g = 0.5 - np.linalg.norm(v[:, :2], axis=1)
    cv, cf, _ = clip_mesh(v, f, g)
    area = trimesh.Trimesh(cv, cf, process=False).area
    assert abs(area / (np.pi * 0.25) - 1) < 2e-3  # polygonal inscribed disk at spacing 0.025
    # Dropping whole faces instead (the naive rule) loses a strip along the boundary.
    naive = trimesh.Trimesh(v, f[(g[f] >= 0).all(1)], process=False).area
    assert naive / (np.pi * 0.25) - 1 < -0.04


def test_all_inside_and_all_outside():
    v, f = _grid(5)
    cv, cf, _ = clip_mesh(v, f, np.ones(len(v)))
    assert len(cf) == len(f)
    cv, cf, _ = clip_mesh(v, f, -np.ones(len(v)))
    assert len(cf) == 0 and len(cv) == 0


def test_meshing_a_grid_too_large_for_memory_fails_early_with_the_estimate():
    import pytest

    from deepcurrents.geometry.curves import Boundary
    from deepcurrents.meshing import extract_surface
    from deepcurrents.models.field import build_field
    from deepcurrents.models.fourier import RandomFourierFeatures
    from deepcurrents.utils.memory import OutOfMemoryEstimate

    field = build_field(RandomFourierFeatures(3, 8), 8, 1, "softplus")
    with pytest.raises(OutOfMemoryEstimate, match=r"resolution 4096³ needs about \d+\.\d GiB"):
        extract_surface(field, Boundary.from_config("circle").segments(), resolution=4096)


def test_adaptive_grid_equals_the_dense_grid_near_the_level_and_gives_the_same_mesh():
    """f = a steep step across a sphere and a plane (a current's f jumps across its sheet): the adaptive grid
    holds the exact values in every cell the level set crosses, so marching cubes returns the dense mesh."""
    import numpy as np
    import torch
    from skimage.measure import marching_cubes

    from deepcurrents.meshing import adaptive_resolution, evaluate_near_level, evaluate_on_grid

    def fn(p):
        sphere = torch.tanh((p.norm(dim=-1) - 0.5) / 0.01)
        return sphere + 0.5 * torch.tanh((p[:, 2] - 0.1) / 0.02)

    res = adaptive_resolution(70)
    assert res == 71 and (res - 1) % 2 == 0
    dense = evaluate_on_grid(fn, res, -1, 1)
    level = 0.2
    adaptive = evaluate_near_level(fn, res, level, -1, 1, chunk=5000)
    crossed = np.zeros_like(dense, dtype=bool)  # fine vertices of cells the dense level set crosses
    above = dense > level
    for axis in range(3):
        diff = np.diff(above, axis=axis)
        sl = [slice(None)] * 3
        sl[axis] = slice(0, -1)
        crossed[tuple(sl)] |= diff
        sl[axis] = slice(1, None)
        crossed[tuple(sl)] |= diff
    assert crossed.sum() > 1000
    np.testing.assert_allclose(adaptive[crossed], dense[crossed], rtol=0, atol=1e-5)  # round-off of the batching
    assert ((adaptive > level) == above).all()  # no spurious crossing anywhere
    vd, fd, _, _ = marching_cubes(dense, level)
    va, fa, _, _ = marching_cubes(adaptive, level)
    np.testing.assert_allclose(va, vd, atol=1e-5)
    np.testing.assert_array_equal(fa, fd)


def _is_conforming(f):
    """Every undirected edge of the (open, planar) mesh is used by at most two faces, once in each direction when
    by two: no T-junction or crack along a cut."""
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    directed = {tuple(x) for x in e.tolist()}
    und, counts = np.unique(np.sort(e, 1), axis=0, return_counts=True)
    interior = und[counts == 2]
    return counts.max() <= 2 and all((i, j) in directed and (j, i) in directed for i, j in interior.tolist())


def test_split_keeps_both_sides_exactly_and_conforming_through_a_vertex_on_the_cut():
    v, f = _grid(11)  # spacing 0.2: the line x = 0.2 passes through grid vertices, x + 0.3 y = 0.05 crosses edges
    cases = [(lambda p: p[:, 0] - 0.2, 0.8 * 2), (lambda p: p[:, 0] + 0.3 * p[:, 1] - 0.05, 2 * (1 - 0.05))]
    for field, area_pos in cases:  # area_pos: the area of {g > 0} in [-1, 1]²
        g = field(v)
        g[np.abs(g) < 1e-12] = 0.0  # grid vertices on x = 0.2 up to rounding: on the cut (split_mesh's contract)
        sv, sf, parent, side, _ = split_mesh(v, f, g)
        mesh = trimesh.Trimesh(sv, sf, process=False)
        assert np.array_equal(sv[: len(v)], v) and np.allclose(field(sv[len(v):]), 0, atol=1e-12)  # cuts on g = 0
        assert abs(mesh.area_faces.sum() - 4.0) < 1e-12  # the same surface, cut up
        assert abs(mesh.area_faces[side > 0].sum() - area_pos) < 1e-12
        assert (np.sign(field(mesh.triangles_center)) == side).all()  # every face lies on the side it says
        assert (mesh.face_normals[:, 2] > 0).all() and mesh.area_faces.min() > 1e-6  # oriented, no degenerate face
        assert _is_conforming(sf)
        assert parent.min() >= 0 and parent.max() < len(f)


def test_split_cuts_several_meshes_that_share_faces_at_the_same_edge_parameters():
    v, f = _grid(7)
    g = v[:, 0] - 0.13 * v[:, 1] + 0.01
    A = np.array([[1.5, 0.2, 0.0], [-0.1, 0.8, 0.3], [0.0, 0.4, 1.1]])
    stacked = np.stack([v, v @ A.T + [1.0, -2.0, 0.5]])  # a second mesh: an affine image of the first
    sv, _, _, _, _ = split_mesh(stacked, f, g, vertex_axis=1)
    assert sv.shape[:2] == (2, len(sv[0])) and sv.shape[1] > len(v)
    assert np.allclose(sv[1], sv[0] @ A.T + [1.0, -2.0, 0.5], atol=1e-12)  # interpolation commutes with affine maps
