"""Trimming the level set outside Γ (`meshing.outer_rim`): the rim beyond the curve goes, a sheet beside it stays.

Fields with known level sets: f = −z with the circle r = 0.5 in z = 0 (the plane; its annulus 0.5 < r < 0.6 is the
rim beyond Γ), and f = −z·(|x − c| − ρ), whose zero set is that plane and a sphere beside the curve that never
touches it. The sign is the circle's: α points along −z on the axis of this counter-clockwise loop (computed), so
a current ∇f + α that vanishes off the disk has ∇f along +z there and f drops across the disk: at the sheet ∇f
points along −z, as the level set of f = −z does.
"""

import numpy as np
import pytest
import torch

from deepcurrents.geometry.biot_savart import loops_to_segments
from deepcurrents.geometry.curves import circle
from deepcurrents.meshing import DEFAULT_TRIM_RADIUS, extract_surface, faint_components, outer_rim

RADIUS = 0.5
# A sphere beside the wire: its centre 0.12 from the circle's point (0.5, 0, 0), so part of it lies within the
# trim radius on the outer side of the curve, and its nearest point is 0.08 (five grid cells) from Γ.
CENTRE, RHO = torch.tensor([0.6, 0.0, 0.07]), 0.04
RESOLUTION = 129  # grid spacing 2/128 = 0.0156 over [-1, 1]: the sphere is five cells across


class PlaneField(torch.nn.Module):
    """f = −z."""

    def __init__(self):
        super().__init__()
        self.w = torch.nn.Parameter(torch.tensor(-1.0))

    def forward(self, x, condition=None):
        return self.w * x[..., 2]


class PlaneAndSphereField(PlaneField):
    """f = −z · (|x − CENTRE| − RHO): zero on the plane z = 0 and on a sphere above it."""

    def forward(self, x, condition=None):
        return self.w * x[..., 2] * ((x - CENTRE.to(x)).norm(dim=-1) - RHO)


def _segments():
    return loops_to_segments(circle(128, radius=RADIUS))


def _radial(mesh):
    c = mesh.triangles_center
    return np.hypot(c[:, 0], c[:, 1]), c


def test_the_annulus_beyond_the_circle_is_trimmed_and_the_disk_kept():
    surf = extract_surface(PlaneField(), _segments(), RESOLUTION, (-1, 1), prune_delta=0)
    r, _ = _radial(surf.mesh)
    assert not ((r > RADIUS + 0.01) & (r < RADIUS + DEFAULT_TRIM_RADIUS - 0.01)).any()  # the rim is gone
    # The disk spanning Γ is whole and cut along the circle: what is left inside the rim's middle is the disk
    # (to the 128-gon's area; a cut a fraction of a cell outside the circle adds 2 % or more).
    disk = surf.mesh.area_faces[r < RADIUS + DEFAULT_TRIM_RADIUS / 2].sum()
    assert disk == pytest.approx(np.pi * RADIUS ** 2, rel=2e-3)
    far = r > RADIUS + DEFAULT_TRIM_RADIUS + 0.02  # beyond the trim radius nothing is tested (prune_delta=0)
    full = extract_surface(PlaneField(), _segments(), RESOLUTION, (-1, 1), prune_delta=0,
                           trim_outside_boundary=False)
    r_full, _ = _radial(full.mesh)
    far_full = r_full > RADIUS + DEFAULT_TRIM_RADIUS + 0.02
    assert surf.mesh.area_faces[far].sum() == pytest.approx(full.mesh.area_faces[far_full].sum(), rel=1e-9)


def test_a_sheet_beside_the_curve_that_does_not_leave_it_is_kept():
    seg = _segments()
    trimmed = extract_surface(PlaneAndSphereField(), seg, RESOLUTION, (-1, 1), prune_delta=0)
    full = extract_surface(PlaneAndSphereField(), seg, RESOLUTION, (-1, 1), prune_delta=0,
                           trim_outside_boundary=False)

    def sphere_area(mesh):
        c = mesh.triangles_center
        return mesh.area_faces[c[:, 2] > RHO / 2].sum()  # the sphere's bottom is at z = 0.03, the plane at 0

    assert sphere_area(full.mesh) == pytest.approx(4 * np.pi * RHO ** 2, rel=0.05)
    assert sphere_area(trimmed.mesh) == pytest.approx(sphere_area(full.mesh), rel=1e-9)  # the whole sphere stays
    r, c = _radial(trimmed.mesh)
    on_plane = c[:, 2] < RHO / 2
    assert not (on_plane & (r > RADIUS + 0.01) & (r < RADIUS + DEFAULT_TRIM_RADIUS - 0.01)).any()  # rim gone


def test_outer_rim_unmarks_only_the_pieces_that_stay_away_from_the_curve():
    # A strip of four vertices in two triangles (0-1-2, 1-2-3) and a lone triangle 4-5-6, all on the outer side.
    faces = np.array([[0, 1, 2], [1, 2, 3], [4, 5, 6]])
    side = np.array([-0.01, -0.02, -0.03, -0.04, -0.05, -0.05, -0.05, 0.02])
    dist = np.array([0.001, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.01])
    rim = outer_rim(side, dist, faces, radius=0.1, touch=0.005)
    np.testing.assert_array_equal(rim[:4], side[:4])  # the strip reaches Γ (vertex 0): trimmed
    np.testing.assert_array_equal(rim[4:7], 0.1)  # the triangle never comes near: kept
    assert rim[7] == side[7]  # on the inner side near Γ: its true side, so a clip cuts along side = 0
    far = outer_rim(side, dist + 0.06, faces, radius=0.1, touch=0.005)  # moved off Γ: the strip no longer reaches it
    np.testing.assert_array_equal(far, np.r_[np.full(7, 0.1), side[7]])
    none = outer_rim(np.abs(side), dist, faces, radius=0.1, touch=0.005)
    np.testing.assert_array_equal(none, np.abs(side))


class PlaneAndFaintSphereField(PlaneField):
    """f = −K·z·min(|x − c|² − r², CAP)·(1 − DIP·exp(−|x − p|²/σ²)) with c = (0, 0, 0.5), r = 0.1: zero on the
    plane z = 0, where |∇f| = K·CAP (|x − c|² ≥ 0.25 there) except for a weak spot around p = (0.2, 0, 0) where it
    dips to (1 − DIP)·K·CAP, and zero on a sphere above the disk, where |∇f| = 2·K·r·|z| ≤ 0.12·K: a sheet with a
    jump and a faint crossing of the level, like the residue a grid leaves inside a closed part."""

    CENTRE, R, K, CAP = torch.tensor([0.0, 0.0, 0.5]), 0.1, 20.0, 0.24
    SPOT, SIGMA, DIP = torch.tensor([0.2, 0.0, 0.0]), 0.05, 0.9

    def forward(self, x, condition=None):
        g = ((x - self.CENTRE.to(x)) ** 2).sum(-1) - self.R ** 2
        dip = 1 - self.DIP * torch.exp(-((x - self.SPOT.to(x)) ** 2).sum(-1) / self.SIGMA ** 2)
        return self.w * self.K * x[..., 2] * g.clamp_max(self.CAP) * dip


def test_the_relative_prune_drops_a_faint_piece_and_keeps_the_sheet_whole():
    """|ω| is K·CAP ± |α| ≈ 4.8 on the plane and 1.6-2.4 on the sphere: ρ = 0.7 of the level set's median (the
    plane's) is ~3.4, so the sphere, a piece of its own, goes; the disk stays whole, its weak spot (|ω| below
    the threshold there) included; the paper's δ keeps both."""
    field, seg = PlaneAndFaintSphereField(), _segments()
    paper = extract_surface(field, seg, RESOLUTION, (-1, 1))
    relative = extract_surface(field, seg, RESOLUTION, (-1, 1), prune_relative=0.7)

    def parts(mesh):
        c = mesh.triangles_center
        above, inner = c[:, 2] > 0.2, np.hypot(c[:, 0], c[:, 1]) < 0.45
        return mesh.area_faces[above].sum(), mesh.area_faces[~above & inner].sum()

    sphere, disk = parts(paper.mesh)
    assert sphere == pytest.approx(4 * np.pi * field.R ** 2, rel=0.02)
    assert disk == pytest.approx(np.pi * 0.45 ** 2, rel=5e-3)
    v = np.asarray(paper.mesh.vertices)
    spot = np.linalg.norm(v - field.SPOT.numpy(), axis=1) < field.SIGMA / 4
    threshold = 0.7 * np.median(paper.omega_norm)  # δ removed nothing: the same vertices
    assert paper.omega_norm[spot].max() < threshold  # a vertex-by-vertex cut would punch a hole here
    sphere_after, disk_after = parts(relative.mesh)
    assert sphere_after == 0.0
    assert disk_after == pytest.approx(disk, rel=1e-9)
    assert len(relative.mesh.vertices) == len(v) - (v[:, 2] > 0.2).sum()  # nothing else went


def test_faint_components_on_two_triangles_of_known_strength():
    """Two separate triangles, |ω| 1 on one and 0.1 on the other, and a vertex no face uses: ρ = 0.5 of the
    median over the used vertices (0.55) marks the faint triangle only; ρ = 0.05 marks nothing."""
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    omega = np.array([1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.0])
    assert faint_components(faces, omega, 0.5).tolist() == [False] * 3 + [True] * 3 + [False]
    assert not faint_components(faces, omega, 0.05).any()
