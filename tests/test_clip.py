"""Clipping a mesh by a scalar field: exact areas on a plane, orientation and connectivity kept."""

import numpy as np
import trimesh

from deepcurrents.geometry.clip import clip_mesh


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
