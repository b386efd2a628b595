"""Where f is averaged for the meshing level (`mesh.level`): over Γ (the paper) or over the target's area samples.

The exact case: the disk Σ of radius R in z = 0 (its border Γ the circle) and f = −z + c·ρ², whose level sets
z = cρ² − s are paraboloids. Over Γ, f = cR², so the paper's level set passes through the curve and lies
c(R² − ρ²) below Σ: a mean vertical distance over the disk of c(R² − E ρ²) = cR²/2 (ρ² is uniform on [0, R²]
for area samples). Over Σ the mean of f is cR²/2, whose level set crosses Σ at ρ² = R²/2 and has a mean
distance c·R²·E|u − ½| = cR²/4 (u uniform on [0, 1]). The slope of the paraboloid is at most 2cR = 0.12, so the
perpendicular distance is the vertical one to within 1 − cos(atan 0.12) < 0.8 %.
"""

import pytest
import torch
from test_reconstruction import disk_fan, target_of

from deepcurrents.config.mesh import MeshSettings
from deepcurrents.errors import ConfigError
from deepcurrents.evaluation.reconstruction import LEVEL_SAMPLES, compare_with_target

R, C = 0.3, 0.2
# 0.0125 per cell over [-0.6, 0.6]: the paraboloid is smooth, so marching cubes' linear interpolation is exact
# to far below the 1 % tolerance.
RESOLUTION = 97


class ParaboloidField(torch.nn.Module):
    """f = −z + C·(x² + y²)."""

    def __init__(self):
        super().__init__()
        self.w = torch.nn.Parameter(torch.tensor(-1.0))

    def forward(self, x, condition=None):
        return self.w * x[..., 2] + C * (x[..., 0] ** 2 + x[..., 1] ** 2)


# The surface rule's level is a mean over LEVEL_SAMPLES area samples: its standard error is
# cR²/√12/√LEVEL_SAMPLES; four of them bound it. The boundary rule averages the exact vertex values (float32).
SURFACE_LEVEL_TOL = 4 * C * R**2 / 12**0.5 / LEVEL_SAMPLES**0.5


@pytest.mark.parametrize("rule, level, tol, distance", [("boundary", C * R**2, 1e-7, C * R**2 / 2),
                                                         ("surface", C * R**2 / 2, SURFACE_LEVEL_TOL, C * R**2 / 4)])
def test_the_level_is_the_mean_of_f_over_the_curve_or_over_the_data(rule, level, tol, distance):
    target = target_of(*disk_fan(R, 256), name="disk")
    mesh = MeshSettings(resolution=RESOLUTION, prune_delta=0.0, trim_outside_boundary=False, mass_samples=0,
                        level=rule)
    metrics, _ = compare_with_target(ParaboloidField(), target, (-0.6, 0.6), 50_000, 0.01, mesh=mesh)
    assert metrics["level"] == pytest.approx(level, abs=tol)
    assert metrics["chamfer_target_to_recon"] == pytest.approx(distance, rel=1e-2)


def test_an_unknown_level_rule_is_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"mesh.level='middle': must be one of boundary, surface"):
        MeshSettings(level="middle")


def test_the_training_callbacks_mesh_with_every_setting_of_the_run(make_config):
    """The end-of-training surface and the time-to-quality evaluations mesh as `src/evaluate.py` does from the same
    config (until 2026-12-20 each callback listed the settings one by one, missed `mesh.level` and meshed a
    level=surface preset at Γ; now both take the whole `mesh:` group)."""
    import hydra
    from omegaconf import OmegaConf

    cfg = make_config(["exp=recon_hand_fast", "budget.train_seconds=60"])
    expected = MeshSettings.from_config(cfg.mesh)
    assert expected.level == "surface" and expected.adaptive  # (the tests' CPU overrides lower the resolution)
    for name in ("surface", "clock"):
        group = OmegaConf.to_container(cfg.callbacks[name], resolve=True)
        assert set(MeshSettings.__dataclass_fields__) <= set(group["mesh"]), name
        assert hydra.utils.instantiate(cfg.callbacks[name]).mesh == expected, name


SIGMA = 0.05  # the blend radius of the test: ≪ R, so the disk's centre is meshed at the level s alone


def blend_weight(rho):
    """w = exp(−d²/2σ²) at radius ρ of the disk (d = R − ρ, the distance to Γ)."""
    return torch.exp(-0.5 * ((R - rho) / SIGMA) ** 2)


def blended_level_of_disk(weight_mean: float) -> float:
    """s with E[f − (f(c) − s)·w] = s over points of z = 0 where E f = cR²/2 (area samples, or the single point
    ρ² = R²/2) and f(c) = cR² on Γ: s = cR²(½ − E w) / (1 − E w)."""
    return C * R**2 * (0.5 - weight_mean) / (1 - weight_mean)


@pytest.mark.parametrize("blend", [0.0, SIGMA])
def test_the_blended_level_passes_through_the_curve_and_is_the_data_level_away_from_it(blend):
    """With mesh.level=surface at the one point ρ² = R²/2 (f = cR²/2 there) and f = cR² on Γ: one level s = cR²/2
    crosses z = 0 at ρ² = R²/2 and runs cR²/2 above Γ; the blended level follows f along Γ (its level set passes
    through Γ) and is s at the centre, R = 6σ from Γ, with s such that the blended field at the level point is s:
    cR²(½ − w) / (1 − w), w the blend's weight there (1.76σ from Γ)."""
    from deepcurrents.geometry.biot_savart import loops_to_segments
    from deepcurrents.meshing import extract_surface

    target = target_of(*disk_fan(R, 256), name="disk")
    rho = R * 0.5**0.5
    at = torch.tensor([[rho, 0.0, 0.0]])
    surf = extract_surface(ParaboloidField(), loops_to_segments([target.vertices[lp] for lp in target.loops]),
                           RESOLUTION, (-0.6, 0.6), prune_delta=0.0, trim_outside_boundary=False, level_points=at,
                           level_blend_radius=blend)
    level = blended_level_of_disk(float(blend_weight(torch.tensor(rho)))) if blend else C * R**2 / 2
    v = surf.mesh.vertices
    rho_v = (v[:, 0] ** 2 + v[:, 1] ** 2) ** 0.5
    at_curve, centre = abs(rho_v - R) < 0.005, rho_v < 0.02
    # the 256-gon's vertices lie on Γ, its segments' points within R(1 − cos(π/256)) = 2e-5 inside: f(c) to 1e-6
    assert surf.level == pytest.approx(level, abs=2e-6)
    assert v[centre, 2].mean() == pytest.approx(-level, abs=1e-4)
    expected_at_curve = 0.0 if blend else C * R**2 / 2  # the paraboloid's slope moves ρ by < 0.005: z to 3e-4
    assert v[at_curve, 2].mean() == pytest.approx(expected_at_curve, abs=4e-4)


def test_over_area_samples_the_blended_fields_mean_is_its_level():
    """Uniform area samples of the disk (ρ = R√u): the blended level is cR²(½ − E w) / (1 − E w), E w by quadrature
    of w(ρ)·2ρ/R² over [0, R]; the uncorrected s = E f = cR²/2 lies cR²·E w / 2(1 − E w) above it. Tolerance: four
    standard errors of the sample means."""
    from deepcurrents.geometry.biot_savart import loops_to_segments
    from deepcurrents.meshing import extract_surface

    target = target_of(*disk_fan(R, 256), name="disk")
    g = torch.Generator().manual_seed(0)
    n = 20_000
    rho, theta = R * torch.rand(n, generator=g).sqrt(), 2 * torch.pi * torch.rand(n, generator=g)
    points = torch.stack([rho * theta.cos(), rho * theta.sin(), torch.zeros(n)], -1)
    grid = torch.linspace(0, R, 100_001, dtype=torch.float64)
    weight_mean = float(torch.trapezoid(blend_weight(grid) * 2 * grid / R**2, grid))
    surf = extract_surface(ParaboloidField(), loops_to_segments([target.vertices[lp] for lp in target.loops]),
                           RESOLUTION, (-0.6, 0.6), prune_delta=0.0, trim_outside_boundary=False,
                           level_points=points, level_blend_radius=SIGMA)
    f = C * rho**2
    w = blend_weight(rho)
    spread = (f - C * R**2 * w).std() + C * R**2 * w.std()  # of the numerator's terms, at one sample
    tol = 4 * float(spread) / n**0.5 / (1 - weight_mean)
    assert surf.level == pytest.approx(blended_level_of_disk(weight_mean), abs=tol)
    assert abs(surf.level - C * R**2 / 2) > 10 * tol  # the correction itself is far above the tolerance


def test_a_negative_blend_radius_is_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"^mesh.level_blend_radius=-0.1: must be a non-negative finite number$"):
        MeshSettings(level_blend_radius=-0.1)
