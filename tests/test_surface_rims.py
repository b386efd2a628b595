"""The rim detector (`deepcurrents.surface_rims`) against constructed cases with known answers.

Meshes built exactly: a disk and a catenoid span their loops (a rim on each, nothing closed); a sphere through a
loop closes over it (no rim, one closed piece, all of the area); a disk beside a sphere has one closed piece of
known area. Through the extraction itself: the level set of f = −z·(|x − c| − ρ) is the plane spanning the circle
and a sphere of radius ρ above it, which is flagged as a closed inner sheet, and a second loop the plane never
reaches is named.
"""

import math

import numpy as np
import pytest
import torch
import trimesh
from test_trim import PlaneField

from deepcurrents.geometry.biot_savart import loops_to_segments
from deepcurrents.geometry.curves import circle
from deepcurrents.meshing import extract_surface
from deepcurrents.surface_rims import RIM_MIN_COVERAGE, check_rims, rim_warnings

CELL = 2 / 128  # the grid spacing of a 129³ extraction over [-1, 1]
RADIUS = 0.5


def ring(n: int, radius: float, z: float = 0.0) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    return np.stack([radius * np.cos(t), radius * np.sin(t), np.full(n, z)], 1)


def disk_mesh(n: int = 96, rings: int = 12, radius: float = RADIUS) -> tuple[np.ndarray, np.ndarray]:
    """A polar triangulation of the disk of `radius` in z = 0, its border the n-gon `ring(n, radius)`."""
    verts = [np.zeros((1, 3))] + [ring(n, radius * k / rings) for k in range(1, rings + 1)]
    v = np.concatenate(verts)
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)]
    for k in range(1, rings):
        a, b = 1 + (k - 1) * n, 1 + k * n
        for i in range(n):
            j = (i + 1) % n
            faces += [[a + i, b + i, b + j], [a + i, b + j, a + j]]
    return v, np.asarray(faces)


def catenoid_mesh(n: int = 96, m: int = 40, c: float = 0.4, h: float = 0.25):
    """The catenoid r = c cosh(z/c) for |z| ≤ h, and its two border circles (n-gons)."""
    z = np.linspace(-h, h, m)
    v = np.concatenate([ring(n, c * np.cosh(zk / c), zk) for zk in z])
    faces = []
    for k in range(m - 1):
        for i in range(n):
            j = (i + 1) % n
            a, b = k * n, (k + 1) * n
            faces += [[a + i, a + j, b + j], [a + i, b + j, b + i]]
    r = c * np.cosh(h / c)
    return v, np.asarray(faces), [ring(n, r, -h), ring(n, r, h)]


def test_the_disk_spans_its_loop():
    v, f = disk_mesh()
    report = check_rims(v, f, [ring(256, RADIUS)], CELL)
    assert report.coverage == (pytest.approx(1.0),)
    assert (report.pieces, report.closed_pieces, report.closed_area_share) == (1, 0, 0.0)
    assert rim_warnings(report.metrics()) == []


def test_the_catenoid_has_a_rim_on_both_circles():
    v, f, loops = catenoid_mesh()
    report = check_rims(v, f, loops, CELL)
    assert report.coverage == (pytest.approx(1.0), pytest.approx(1.0))
    assert report.loops_without_rim == () and report.closed_pieces == 0


def test_a_sphere_through_the_loop_closes_over_it():
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=RADIUS)
    report = check_rims(sphere.vertices, sphere.faces, [ring(256, RADIUS)], CELL)
    assert report.coverage == (0.0,)  # no border at all
    assert (report.closed_pieces, report.closed_area_share) == (1, 1.0)
    lines = rim_warnings(report.metrics(), "hand 0")
    assert len(lines) == 2 and lines[0].startswith("hand 0 has no rim on loop 0 (0% of it)")
    assert "1 closed piece(s)" in lines[1] and "100.0% of its area" in lines[1]


def test_a_bubble_beside_the_disk_is_one_closed_piece_of_its_area():
    v, f = disk_mesh()
    bubble = trimesh.creation.icosphere(subdivisions=3, radius=0.1)
    bv = bubble.vertices + [0.0, 0.0, 0.4]
    report = check_rims(np.concatenate([v, bv]), np.concatenate([f, bubble.faces + len(v)]), [ring(256, RADIUS)], CELL)
    disk_area = trimesh.Trimesh(v, f).area
    assert report.coverage == (pytest.approx(1.0),)
    assert (report.pieces, report.closed_pieces) == (2, 1)
    assert report.closed_area_share == pytest.approx(bubble.area / (bubble.area + disk_area), rel=1e-9)


def test_a_half_covered_loop_is_short_of_a_rim():
    # The disk's border follows the loop only where the loop runs on it: half a circle of the disk's radius
    # and half of one 0.125 larger, two tolerances away; the two nearly radial steps between them leave the
    # border linearly, so half of each (0.0625 of 0.125) is within the tolerance.
    v, f = disk_mesh()
    loop = ring(512, RADIUS)
    upper = loop[:, 1] > 0
    loop[upper, :2] *= 1.25
    coverage = check_rims(v, f, [loop], CELL).coverage[0]
    length = np.linalg.norm(loop - np.roll(loop, -1, 0), axis=1)
    on_disk, step = ~upper & ~np.roll(upper, -1), upper != np.roll(upper, -1)
    covered = (length[on_disk].sum() + 0.5 * length[step].sum()) / length.sum()
    assert coverage == pytest.approx(covered, abs=0.01) and coverage < RIM_MIN_COVERAGE


def test_bad_cell_and_an_empty_mesh():
    with pytest.raises(ValueError, match="cell must be positive"):
        check_rims(np.zeros((0, 3)), np.zeros((0, 3), int), [ring(8, 0.5)], 0.0)
    report = check_rims(np.zeros((0, 3)), np.zeros((0, 3), int), [ring(8, 0.5), ring(8, 0.2)], CELL)
    assert report.coverage == (0.0, 0.0) and report.pieces == 0 and report.closed_area_share == 0.0


# ---------------------------------------------------------------- through the extraction of known fields
# PlaneField (test_trim): f = −z, whose level set through a circle in z = 0 is the plane, trimmed outside it.

CENTRE, RHO = torch.tensor([0.0, 0.0, 0.45]), 0.2  # a sphere above the disk, 0.25 from the plane at its lowest


class PlaneAndBubbleField(PlaneField):
    """f = −z · (|x − CENTRE| − RHO): zero on the plane and on a closed sphere inside the upper half-space."""

    def forward(self, x, condition=None):
        return self.w * x[..., 2] * ((x - CENTRE.to(x)).norm(dim=-1) - RHO)


def test_an_extracted_closed_inner_sheet_is_flagged_with_its_area():
    loops = circle(128, radius=RADIUS)
    surf = extract_surface(PlaneAndBubbleField(), loops_to_segments(loops), 129, (-1, 1))
    report = check_rims(surf.mesh.vertices, surf.mesh.faces, [lp.numpy() for lp in loops], CELL)
    assert report.loops_without_rim == ()
    assert report.closed_pieces == 1
    closed_area = report.closed_area_share * surf.mesh.area
    assert closed_area == pytest.approx(4 * math.pi * RHO ** 2, rel=0.02)
    assert any("1 closed piece(s)" in line for line in rim_warnings(report.metrics()))


def test_a_loop_the_level_set_never_reaches_is_named():
    near, far = circle(128, radius=RADIUS)[0], circle(128, radius=0.3, z=0.5)[0]
    surf = extract_surface(PlaneField(), loops_to_segments([near, far]), 129, (-1, 1), level_points=near)
    report = check_rims(surf.mesh.vertices, surf.mesh.faces, [near.numpy(), far.numpy()], CELL)
    assert report.coverage[0] == pytest.approx(1.0) and report.coverage[1] == 0.0
    assert report.loops_without_rim == (1,) and report.closed_pieces == 0
    (line,) = rim_warnings(report.metrics(), "the disk")
    assert line.startswith("the disk has no rim on loop 1 (0% of it)")
