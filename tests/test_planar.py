"""The planar case (Figure 1) against exact answers: the point-pair form's circulations, the exact current of the
segment (∇f* + α = 0 off the segment, f* jumping by `scale` across it), and the semicircle metric."""

import math

import pytest
import torch

from deepcurrents.data.planar import PlanarPairData, semicircle_points
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE
from deepcurrents.geometry.point_pair import point_pair_form
from deepcurrents.riemannian_metric import SemicircleMetric

A, B = torch.tensor([-0.4, 0.0], dtype=torch.float64), torch.tensor([0.4, 0.0], dtype=torch.float64)


def circulation(center, radius, n=4000):
    """∮ α · dl over a counter-clockwise circle (midpoint rule; exact for the smooth integrand up to ~1e-12)."""
    t = torch.linspace(0, 2 * math.pi, n + 1, dtype=torch.float64)[:-1] + math.pi / n
    pts = torch.as_tensor(center, dtype=torch.float64) + radius * torch.stack([t.cos(), t.sin()], 1)
    tangent = radius * torch.stack([-t.sin(), t.cos()], 1) * (2 * math.pi / n)
    return float((point_pair_form(pts, A, B) * tangent).sum())


def test_circulation_is_plus_scale_around_the_end_minus_around_the_start_and_zero_around_both():
    assert circulation(B, 0.1) == pytest.approx(BIOT_SAVART_SCALE, rel=1e-9)
    assert circulation(A, 0.1) == pytest.approx(-BIOT_SAVART_SCALE, rel=1e-9)
    assert circulation((0.0, 0.0), 0.9) == pytest.approx(0.0, abs=1e-12)
    assert circulation((0.0, 0.7), 0.2) == pytest.approx(0.0, abs=1e-12)  # encloses neither


def exact_f(x):
    """f* = −scale (θ_b − θ_a)/2π: smooth off the segment [a, b], jumping by scale across it."""
    theta = lambda p: torch.atan2(x[..., 1] - p[1], x[..., 0] - p[0])
    return -BIOT_SAVART_SCALE * (theta(B) - theta(A)) / (2 * math.pi)


def test_exact_segment_current_cancels_alpha_off_the_segment_and_jumps_by_scale_across_it():
    g = torch.Generator().manual_seed(0)
    x = (2 * torch.rand(2000, 2, generator=g, dtype=torch.float64) - 1)
    x = x[(x[:, 1].abs() > 1e-3) | (x[:, 0].abs() > 0.41)].requires_grad_(True)  # off the segment
    (grad,) = torch.autograd.grad(exact_f(x).sum(), x)
    alpha = point_pair_form(x.detach(), A, B)
    assert torch.allclose(grad + alpha, torch.zeros_like(alpha), atol=1e-12 + 1e-9 * float(alpha.abs().max()))
    above, below = torch.tensor([[0.1, 1e-9]], dtype=torch.float64), torch.tensor([[0.1, -1e-9]], dtype=torch.float64)
    assert float(exact_f(below) - exact_f(above)) == pytest.approx(BIOT_SAVART_SCALE, rel=1e-6)
    outside = torch.tensor([[0.8, 1e-9], [0.8, -1e-9]], dtype=torch.float64)  # no jump beyond the end points
    assert float(exact_f(outside)[0] - exact_f(outside)[1]) == pytest.approx(0.0, abs=1e-12)


def test_point_pair_form_is_finite_at_the_end_points():
    a = point_pair_form(torch.stack([A, B]).float(), A.float(), B.float())
    assert torch.isfinite(a).all()
    # at each end point its own vortex is clamped to 0: what is left is the other end's vortex, exactly
    d = (A - B).float()
    other = BIOT_SAVART_SCALE / (2 * math.pi) * torch.stack([-d[1], d[0]]) / (d * d).sum()
    torch.testing.assert_close(a[0], other)  # at A: + vortex(B)
    torch.testing.assert_close(a[1], other)  # at B: − vortex(A) = + rot(A − B)/|A − B|² as well


def test_semicircle_metric_charges_nothing_for_its_normal_current_and_is_euclidean_below_the_diameter():
    m = SemicircleMetric((0.0, 0.0), 0.4)
    arc = torch.tensor(semicircle_points(A.numpy(), B.numpy(), 101), dtype=torch.float32)[None]
    normal = arc / arc.norm(dim=-1, keepdim=True)
    assert m(normal, {"points": arc}).abs().max() < 1e-6  # ω ∝ n on the semicircle costs zero
    tangent = torch.stack([-normal[..., 1], normal[..., 0]], -1)
    assert torch.allclose(m(tangent, {"points": arc}), torch.ones(1, 101), atol=1e-6)
    below = torch.tensor([[[0.1, -0.3], [-0.5, -0.01]]])
    omega = torch.tensor([[[0.3, -0.4], [1.0, 2.0]]])
    assert torch.allclose(m(omega, {"points": below}), omega.norm(dim=-1))


def test_planar_data_rejects_a_degenerate_pair():
    with pytest.raises(ConfigError, match="coincide"):
        PlanarPairData(start=(0.1, 0.2), end=(0.1, 0.2))
    with pytest.raises(ConfigError, match="2-D points"):
        PlanarPairData(start=(0.1, 0.2, 0.0), end=(0.3, 0.2, 0.0))
    with pytest.raises(ConfigError, match="radius"):
        SemicircleMetric((0, 0), -1.0)


def test_planar_experiments_train_through_the_shared_module(make_config, tmp_path):
    from deepcurrents.training import train

    cfg = make_config(["exp=planar_semicircle", "trainer.max_steps=5", "data.points_per_step=256"])
    metrics = train(cfg)
    assert {"mass_length", "mean_distance_to_segment", "mean_distance_to_semicircle"} <= set(metrics)
    assert (tmp_path / "surface" / "planar.png").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("exp,on,off", [("planar_segment", "segment", "semicircle"),
                                        ("planar_semicircle", "semicircle", "segment")])
def test_figure1_the_current_moves_onto_the_metrics_shortest_curve(make_config, exp, on, off):
    """2000 steps (minutes on 2 cores): most mass near the curve the metric makes shortest, little near the other.
    Measured (2-core CPU, outputs/figures/cpu): segment run 0.44 vs 0.12, semicircle run 0.50 vs 0.06."""
    from deepcurrents.training import train

    metrics = train(make_config([f"exp={exp}"]))
    assert metrics[f"mass_fraction_near_{on}"] > 0.3, metrics
    assert metrics[f"mass_fraction_near_{off}"] < 0.2, metrics
