"""The shape-space measures (deepcurrents.shape_space_measures) against constructed cases with known answers."""

import math

import numpy as np
import pytest
import torch

from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE
from deepcurrents.mesh_comparison import compare_meshes
from deepcurrents.shape_space_measures import code_usage, fragments, lookup_baseline, sharpness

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


def border(v: np.ndarray, n: int = 12) -> np.ndarray:
    """The border ring of `square`'s vertices (4(n-1), 3), in order around the square."""
    idx = np.arange(n * n).reshape(n, n)
    ring = np.concatenate([idx[:-1, 0], idx[-1, :-1], idx[:0:-1, -1], idx[0, :0:-1]])
    return v[ring]


def rigid(v: np.ndarray, angle: float, axis: int, shift) -> np.ndarray:
    """v (n, 3) rotated by `angle` about a coordinate axis, then shifted."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return v @ r.T + np.asarray(shift, np.float64)


def test_lookup_baseline_of_sheets_at_known_heights_above_the_loops():
    """Training sheets at heights 0.3, 0.1, 0.2 over loops at z = 0 (aligning the loops is the identity): every
    point of the target sheet (z = 0) is exactly h from sheet h, so the lookup is 0.1, training mesh 1."""
    target_v, target_f = square(0.0)
    loops = border(target_v)
    training = [(*square(h), loops) for h in (0.3, 0.1, 0.2)]
    m = lookup_baseline((target_v, target_f), loops, training, n_samples=4000)
    assert m["lookup_shape"] == 1 and m["lookup_chamfer_target_to_recon"] == pytest.approx(0.1, rel=1e-9)
    # the target and its loops moved rigidly: each sheet is moved with the loops, the distances stay
    moved = lookup_baseline((rigid(target_v, 0.7, 0, [0.1, -0.2, 0.3]), target_f),
                            rigid(loops, 0.7, 0, [0.1, -0.2, 0.3]), training, n_samples=4000)
    assert moved["lookup_shape"] == 1 and moved["lookup_chamfer_target_to_recon"] == pytest.approx(0.1, rel=1e-9)


def test_lookup_baseline_finds_a_rigid_copy_of_the_target_among_farther_meshes():
    """A training mesh that is the target moved rigidly (loops with it) is at distance 0 once moved back; the
    others stay where they are, and the value is the one compare_meshes gives on the same samples."""
    v, f = square(0.0)
    bumped = v.copy()
    # a bump of height 0.2 that vanishes on the border: the sheet's loops are the bump's, aligning them is the
    # identity, and the bump is not a rigid copy of the sheet
    bumped[:, 2] = 0.2 * (HALF**2 - v[:, 0] ** 2) * (HALF**2 - v[:, 1] ** 2) / HALF**4
    copy = rigid(bumped, -1.1, 2, [0.5, 0.0, -0.4])
    training = [(v, f, border(v)), (copy, f, border(copy))]
    m = lookup_baseline((bumped, f), border(bumped), training, n_samples=4000, seed=3)
    assert m["lookup_shape"] == 1 and m["lookup_chamfer_target_to_recon"] == pytest.approx(0.0, abs=1e-9)
    alone = lookup_baseline((bumped, f), border(bumped), training[:1], n_samples=4000, seed=3)
    flat = compare_meshes(bumped, f, v, f, n_samples=4000, seed=3)["chamfer_target_to_recon"]
    assert alone["lookup_shape"] == 0 and alone["lookup_chamfer_target_to_recon"] == pytest.approx(flat, rel=1e-12)
    assert flat > 0.01  # the bump is far enough from the flat sheet for the choice above to mean something


def test_lookup_baseline_needs_corresponding_loops_and_a_training_mesh():
    v, f = square(0.0)
    with pytest.raises(ValueError, match="training mesh 0 has loops of 8 vertices, the target 44"):
        lookup_baseline((v, f), border(v), [(v, f, border(v)[:8])])
    with pytest.raises(ValueError, match="at least one training mesh"):
        lookup_baseline((v, f), border(v), [])
