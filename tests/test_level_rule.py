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


@pytest.mark.parametrize("blend", [0.0, SIGMA])
def test_the_blended_level_passes_through_the_curve_and_is_the_data_level_away_from_it(blend):
    """With mesh.level=surface, s = cR²/2 and f = cR² on Γ: one level crosses z = 0 at ρ² = R²/2 and runs cR²/2
    above Γ; the blended level follows f along Γ there (f(c(x)) − s = cR²/2), so its level set passes through Γ,
    and is s (z = −cR²/2) at the centre, R = 6σ from Γ."""
    from deepcurrents.geometry.biot_savart import loops_to_segments
    from deepcurrents.meshing import extract_surface

    target = target_of(*disk_fan(R, 256), name="disk")
    at = torch.tensor([[R * 0.5**0.5, 0.0, 0.0]])  # f there is cR²/2 = s: the surface rule's level, exactly
    surf = extract_surface(ParaboloidField(), loops_to_segments([target.vertices[lp] for lp in target.loops]),
                           RESOLUTION, (-0.6, 0.6), prune_delta=0.0, trim_outside_boundary=False, level_points=at,
                           level_blend_radius=blend)
    v = surf.mesh.vertices
    rho = (v[:, 0] ** 2 + v[:, 1] ** 2) ** 0.5
    at_curve, centre = abs(rho - R) < 0.005, rho < 0.02
    assert surf.level == pytest.approx(C * R**2 / 2, rel=1e-6)
    assert v[centre, 2].mean() == pytest.approx(-C * R**2 / 2, abs=1e-4)
    expected_at_curve = 0.0 if blend else C * R**2 / 2  # the paraboloid's slope moves ρ by < 0.005: z to 3e-4
    assert v[at_curve, 2].mean() == pytest.approx(expected_at_curve, abs=4e-4)


def test_a_negative_blend_radius_is_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"^mesh.level_blend_radius=-0.1: must be a non-negative finite number$"):
        MeshSettings(level_blend_radius=-0.1)
