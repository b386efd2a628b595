"""The shape-space measures (deepcurrents.shape_space_measures) against constructed cases with known answers."""

import math

import numpy as np
import pytest
import torch

from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE
from deepcurrents.shape_space_measures import code_usage, fragments, sharpness

HALF = 0.4  # the test sheet is the square [-HALF, HALF]² × {z0}: area exactly 0.64
JUMP = 4 * math.pi * BIOT_SAVART_SCALE  # |ω| integrated across a converged sheet (mass_to_area's unit)


def square(z0: float = 0.0, n: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated square sheet at height z0: vertices (n², 3), faces (2(n-1)², 3)."""
    s = np.linspace(-HALF, HALF, n)
    x, y = np.meshgrid(s, s, indexing="ij")
    v = np.stack([x.ravel(), y.ravel(), np.full(x.size, z0)], 1)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return v, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def gaussian_sheet(width: float):
    """ω = JUMP · e_z · φ(z) over the square, φ a unit-mass Gaussian of std `width` (mass = JUMP · 0.64)."""

    def omega(x: torch.Tensor) -> torch.Tensor:
        inside = (x[:, 0].abs() < HALF) & (x[:, 1].abs() < HALF)
        phi = torch.exp(-0.5 * (x[:, 2] / width) ** 2) / (width * math.sqrt(2 * math.pi))
        out = torch.zeros_like(x)
        out[:, 2] = JUMP * phi * inside
        return out

    return omega


def test_a_sharp_sheet_has_its_mass_on_the_mesh_and_the_mesh_area():
    v, f = square()
    m = sharpness(gaussian_sheet(0.002), v, f, radius=0.02)
    assert m["mesh_area"] == pytest.approx(0.64, rel=1e-12)
    assert m["mass_to_mesh_area"] == pytest.approx(1.0, abs=0.01)
    assert m["mass_near_mesh_share"] == pytest.approx(1.0, abs=1e-6)


def test_a_spread_sheet_has_the_gaussian_share_of_its_mass_in_the_band():
    v, f = square()
    width, r = 0.1, 0.02
    m = sharpness(gaussian_sheet(width), v, f, radius=r)
    assert m["mass_to_mesh_area"] == pytest.approx(1.0, abs=0.02)  # all of the mass is still there
    assert m["mass_near_mesh_share"] == pytest.approx(math.erf(r / (width * math.sqrt(2))), abs=0.01)  # 0.159


def test_a_uniform_current_is_spread_over_the_whole_domain():
    v, f = square()
    b = 0.01

    def omega(x):
        return torch.stack([torch.full_like(x[:, 0], b), torch.zeros_like(x[:, 0]), torch.zeros_like(x[:, 0])], 1)

    m = sharpness(omega, v, f, radius=0.02)
    area = 8 * b / JUMP  # vol(U) · b / (4π · scale)
    assert m["mass_area"] == pytest.approx(area, rel=0.01)
    assert m["mass_to_mesh_area"] == pytest.approx(area / 0.64, rel=0.01)
    assert m["mass_near_mesh_share"] == pytest.approx(2 * 0.02 * 0.64 / 8, rel=0.02)  # the band's volume share


def test_sharpness_of_an_empty_mesh_and_bad_settings():
    m = sharpness(gaussian_sheet(0.01), np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    assert m["mesh_area"] == 0 and math.isnan(m["mass_to_mesh_area"]) and math.isnan(m["mass_near_mesh_share"])
    with pytest.raises(ValueError, match="radius"):
        sharpness(gaussian_sheet(0.01), *square(), radius=0.0)


def test_fragments_of_a_sheet_with_a_loose_piece():
    """A sheet of area 0.64 and a loose square of half its side (area 0.16) 0.3 above it: a fifth is stray."""
    v, f = square()
    v_loose, f_loose = square(0.3)
    v_loose[:, :2] *= 0.5
    both_v, both_f = np.concatenate([v, v_loose]), np.concatenate([f, f_loose + len(v)])
    assert fragments(v, f) == {"components": 1, "stray_area_share": 0.0}
    m = fragments(both_v, both_f)
    assert m["components"] == 2 and m["stray_area_share"] == pytest.approx(0.16 / 0.80, rel=1e-12)
    # faces touching only at a vertex are two pieces: components join through shared edges
    tips = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
    assert fragments(tips, np.array([[0, 1, 2], [0, 3, 4]]))["components"] == 2
    empty = fragments(np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    assert empty["components"] == 0 and math.isnan(empty["stray_area_share"])


def test_code_usage_of_two_planes_of_known_separation():
    """Training meshes 0.2 apart, decoded shapes 0.1 apart at the same boundary: half of the difference."""
    data = code_usage(square(0.0), square(0.1), square(0.0), square(0.2))
    assert data["data_chamfer"] == pytest.approx(0.2, rel=1e-9)
    assert data["decoded_chamfer"] == pytest.approx(0.1, rel=1e-9)
    assert data["code_usage"] == pytest.approx(0.5, rel=1e-9)
    assert code_usage(square(0.0), square(0.2), square(0.0), square(0.2))["code_usage"] == pytest.approx(1.0)
    same = code_usage(square(0.05), square(0.05), square(0.0), square(0.2))
    assert same["code_usage"] == pytest.approx(0.0, abs=1e-12)  # the codes change nothing


def test_code_usage_is_undefined_for_an_empty_decoded_shape_or_identical_meshes():
    empty = (np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    assert math.isnan(code_usage(empty, square(0.1), square(0.0), square(0.2))["code_usage"])
    assert math.isnan(code_usage(square(0.0), square(0.1), square(0.0), square(0.0))["code_usage"])
