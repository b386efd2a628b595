"""Exact identities of the Biot–Savart 1-form."""

import math

import numpy as np
import pytest
import torch

from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE, biot_savart, loops_to_segments, pad_segments
from deepcurrents.geometry.curves import circle, hopf_link, trefoil


@pytest.fixture(autouse=True)
def _float64():
    """These identities are checked in float64; restore the default afterwards (it is process-global)."""
    old = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    yield
    torch.set_default_dtype(old)


def _points_away_from(loops, n, min_dist, seed=0):
    g = torch.Generator().manual_seed(seed)
    x = torch.rand(4 * n, 3, generator=g, dtype=torch.float64) * 2 - 1
    verts = torch.cat(loops)
    d = torch.cdist(x, verts).min(1).values
    return x[d > min_dist][:n]


def _quadrature(x, loops, order=64, subdivisions=8):
    """∫_Γ dℓ × (y − x)/|y − x|³ by Gauss–Legendre quadrature on every (subdivided) segment."""
    nodes, weights = np.polynomial.legendre.leggauss(order)
    s = torch.as_tensor((nodes + 1) / 2)
    w = torch.as_tensor(weights / 2)
    total = torch.zeros_like(x)
    for seg in loops_to_segments(loops):
        a, b = seg[0], seg[1]
        for k in range(subdivisions):
            a_k = a + (b - a) * k / subdivisions
            b_k = a + (b - a) * (k + 1) / subdivisions
            y = a_k + s[:, None] * (b_k - a_k)  # (Q, 3)
            r = y[None] - x[:, None]  # (N, Q, 3)
            dl = (b_k - a_k).expand_as(r)
            integrand = torch.linalg.cross(dl, r, dim=-1) / r.norm(dim=-1, keepdim=True) ** 3
            total += (w[None, :, None] * integrand).sum(1)
    return BIOT_SAVART_SCALE * total


@pytest.mark.parametrize("loops", [circle(12), trefoil(30), hopf_link(20)], ids=["circle", "trefoil", "hopf"])
def test_matches_quadrature(loops):
    x = _points_away_from(loops, 200, 0.05)
    exact = _quadrature(x, loops)
    got = biot_savart(x, loops_to_segments(loops))
    rel = (got - exact).norm(dim=-1) / exact.norm(dim=-1)
    assert rel.max() < 1e-5, rel.max()


def test_circulation_around_the_wire_is_4pi_scale():
    loops = circle(40)
    seg = loops_to_segments(loops)
    # A small circle of radius 0.03 around the midpoint of segment 0, in the plane normal to the segment.
    a, b = seg[0]
    mid, t = (a + b) / 2, (b - a) / (b - a).norm()
    u = torch.linalg.cross(t, torch.tensor([0.0, 0.0, 1.0]))
    u = u / u.norm()
    v = torch.linalg.cross(t, u)
    n = 4000
    th = torch.arange(n) * (2 * math.pi / n)
    rad = 0.03
    p = mid + rad * (torch.cos(th)[:, None] * u + torch.sin(th)[:, None] * v)
    dp = rad * (-torch.sin(th)[:, None] * u + torch.cos(th)[:, None] * v) * (2 * math.pi / n)
    circulation = (biot_savart(p, seg) * dp).sum()
    # (u, v, t) is right-handed, so the small circle turns positively about the wire's direction t. α♯ is
    # ∫ dℓ × (y − x)/|y − x|³ (eq. 15: vectors from x to the curve), the negative of the physical field
    # ∫ dℓ × (x − y)/|x − y|³ whose circulation is +4π: α's is −4π·scale (a flipped α would give +).
    assert torch.dot(torch.linalg.cross(u, v), t) == pytest.approx(1.0)
    assert circulation == pytest.approx(-4 * math.pi * BIOT_SAVART_SCALE, abs=1e-8)
    # A loop that does not link the wire has zero circulation.
    far = p + torch.tensor([0.0, 0.0, 0.5])
    assert abs((biot_savart(far, seg) * dp).sum()) < 1e-10


def _solid_angle(x, loop):
    """Signed solid angle (..., N) of a planar polygon (V, 3) seen from x (..., N, 3) (van Oosterom–Strackee,
    fan from vertex 0); differentiable, so that f = SCALE·Ω can serve as an exact field."""
    om = torch.zeros(x.shape[:-1], dtype=x.dtype)
    for i in range(1, loop.shape[0] - 1):
        r1, r2, r3 = loop[0] - x, loop[i] - x, loop[i + 1] - x
        n1, n2, n3 = r1.norm(dim=-1), r2.norm(dim=-1), r3.norm(dim=-1)
        num = (r1 * torch.linalg.cross(r2, r3, dim=-1)).sum(-1)
        den = n1 * n2 * n3 + (r1 * r2).sum(-1) * n3 + (r1 * r3).sum(-1) * n2 + (r2 * r3).sum(-1) * n1
        om = om + 2 * torch.atan2(num, den)
    return om


def test_planar_loop_equals_minus_gradient_of_solid_angle():
    # A non-convex planar hexagon, tilted out of the coordinate planes.
    loop = torch.tensor([[0.5, 0, 0], [0.2, 0.2, 0], [0, 0.5, 0], [-0.5, 0.1, 0], [-0.2, -0.4, 0], [0.3, -0.3, 0]])
    rot = torch.linalg.matrix_exp(torch.tensor([[0, -0.3, 0.5], [0.3, 0, -0.2], [-0.5, 0.2, 0]]))
    loop = loop @ rot.T
    x = _points_away_from([loop], 100, 0.1, seed=1)
    h = 1e-5
    grad = torch.stack([(_solid_angle(x + h * e, loop) - _solid_angle(x - h * e, loop)) / (2 * h)
                        for e in torch.eye(3)], -1)
    alpha = biot_savart(x, loops_to_segments([loop]))
    err = (alpha + BIOT_SAVART_SCALE * grad).norm(dim=-1) / alpha.norm(dim=-1)
    assert err.max() < 1e-6, err.max()


def test_divergence_free_away_from_curve():
    loops = trefoil(50)
    seg = loops_to_segments(loops)
    x = _points_away_from(loops, 100, 0.1, seed=2)
    h = 1e-5
    div = sum((biot_savart(x + h * e, seg) - biot_savart(x - h * e, seg))[:, i] / (2 * h)
              for i, e in enumerate(torch.eye(3)))
    jac_scale = biot_savart(x, seg).norm(dim=-1) / 0.1  # |∇α| ~ |α| / distance
    assert (div.abs() / jac_scale).max() < 1e-6


def test_finite_on_and_near_the_curve():
    loops = circle(16)
    seg = loops_to_segments(loops).float()
    verts = loops[0].float()
    mids = seg.mean(1)
    along = seg[:, 0] + 2.0 * (seg[:, 1] - seg[:, 0])  # on a segment's line, beyond its end
    x = torch.cat([verts, mids, along, verts + 1e-7])
    a = biot_savart(x, seg)
    assert torch.isfinite(a).all()
    # on a segment's line beyond its end its own term vanishes (dℓ × (y − x) = 0 along the whole segment): α
    # there is exactly the sum of the other segments
    for i in range(len(seg)):
        others = torch.cat([seg[:i], seg[i + 1:]])
        torch.testing.assert_close(biot_savart(along[i:i + 1], seg), biot_savart(along[i:i + 1], others))


def test_chunking_padding_and_batching_do_not_change_the_result():
    loops = hopf_link(30)
    seg = loops_to_segments(loops)
    x = _points_away_from(loops, 300, 0.02, seed=3)
    full = biot_savart(x, seg)
    assert torch.allclose(biot_savart(x, seg, max_pairs=7 * seg.shape[0]), full, rtol=0, atol=1e-15)
    batch = pad_segments([seg, seg[:30]])  # second item: the first loop only, padded with zero segments
    out = biot_savart(torch.stack([x, x]), batch)
    assert torch.allclose(out[0], full, atol=1e-15)
    assert torch.allclose(out[1], biot_savart(x, loops_to_segments(loops[:1])), atol=1e-15)


@pytest.mark.parametrize("loops", [circle(12), trefoil(30), hopf_link(20)], ids=["circle", "trefoil", "hopf"])
def test_fused_form_equals_the_reference_form(loops):
    """The fast form (one weight per pair, two matrix products) is the same field as eq. 15 as written."""
    seg = loops_to_segments(loops)
    x = _points_away_from(loops, 400, 1e-3, seed=5)
    ref = biot_savart(x, seg, method="reference")
    fused = biot_savart(x, seg, method="fused")
    assert torch.allclose(fused, ref, rtol=1e-11, atol=1e-15)
    batch = pad_segments([seg, seg[:7]])
    assert torch.allclose(biot_savart(torch.stack([x, x]), batch, method="fused"),
                          biot_savart(torch.stack([x, x]), batch, method="reference"), rtol=1e-11, atol=1e-15)


@pytest.mark.parametrize("method", ["reference", "fused"])
@pytest.mark.parametrize("min_dist,tol", [(1e-2, 1e-4), (1e-3, 2e-3)])
def test_float32_error_against_float64(method, min_dist, tol):
    """What training sees (fp32): relative error per point against fp64, at points at least min_dist from Γ."""
    loops = trefoil(100)
    seg = loops_to_segments(loops)
    g = torch.Generator().manual_seed(1)
    # Points close to Γ on purpose: near each vertex, at distances from min_dist up to 10 min_dist.
    verts = torch.cat(loops)
    offsets = torch.randn(20 * len(verts), 3, generator=g)
    offsets *= (min_dist * (1 + 9 * torch.rand(len(offsets), 1, generator=g))) / offsets.norm(dim=1, keepdim=True)
    x = verts.repeat(20, 1) + offsets
    x = x[torch.cdist(x, verts).min(1).values >= min_dist]
    exact = biot_savart(x, seg, method="reference")
    approx = biot_savart(x.float(), seg.float(), method=method).double()
    rel = (approx - exact).norm(dim=1) / exact.norm(dim=1)
    assert float(rel.max()) < tol, float(rel.max())


@pytest.mark.parametrize("dist", [1e-4, 3e-5])
def test_float32_beside_a_segment_is_as_accurate_as_the_formula_as_written(dist):
    """Beside a segment's middle r⁰ and r¹ point almost opposite ways and |r⁰||r¹| + r⁰·r¹ cancels; the fused form
    must not lose more to that in fp32 than eq. 15 as written does (measured: both 2e-4 at 1e-4 from Γ, 7e-4 at
    3e-5; the sum taken as it stands: 5e-3 and 6e-2)."""
    seg = loops_to_segments(trefoil(100))
    g = torch.Generator().manual_seed(2)
    t = seg[:, 1] - seg[:, 0]
    t = t / t.norm(dim=1, keepdim=True)
    n = torch.randn(len(seg), 3, generator=g)
    n = n - (n * t).sum(1, keepdim=True) * t
    x = seg.mean(1) + dist * n / n.norm(dim=1, keepdim=True)  # off each segment's midpoint, across it
    exact = biot_savart(x, seg, method="reference")
    err = {m: float(((biot_savart(x.float(), seg.float(), method=m).double() - exact).norm(dim=1)
                     / exact.norm(dim=1)).max()) for m in ("reference", "fused")}
    assert err["fused"] < 1.5 * err["reference"], err


def test_unknown_method_is_named():
    with pytest.raises(ValueError, match="unknown Biot–Savart method 'fast'"):
        biot_savart(torch.zeros(1, 3), loops_to_segments(circle(8)), method="fast")
