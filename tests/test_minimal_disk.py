"""A short disk run (CI size) whose bounds fail for a wrong current (issue 2).

The exact minimal surface spanning a circle of radius 0.5 at z = 0 is the flat disk, area π/4. The run is
far too short to converge (the benchmark measures convergence); the bounds below are set from what a
correct current reaches in this budget and are checked to *fail* for a zero network, a wrong sign of α, a
missing α and a wrong scale of α.
"""

import math

import pytest
import torch

from deepcurrents.checkpoint import load_field
from deepcurrents.current import mass_to_area
from deepcurrents.diagnostics import flux_through
from deepcurrents.evaluation import estimate_mean_density
from deepcurrents.geometry.biot_savart import biot_savart
from deepcurrents.geometry.curves import Boundary
from deepcurrents.training import train

DISK_AREA = math.pi / 4
STEPS = 300
# The paper's network and learning rate (smaller networks barely move in this budget: see the README's
# convergence notes); only the step count is cut.
CI_OVERRIDES = ["boundary=circle", f"trainer.max_steps={STEPS}", "mesh.resolution=64"]


def disk_checks(field, alpha_fn):
    """Mass-derived area and axial flux (in units of 4π·scale) of the current ∇f + alpha_fn."""
    feet = torch.tensor([[r * math.cos(t), r * math.sin(t), 0.0] for r in (0.0, 0.2, 0.35)
                         for t in (0.0, 2.0, 4.0)])
    flux = flux_through(field, alpha_fn, feet, torch.tensor([0.0, 0.0, 1.0]), 0.15)
    mean = estimate_mean_density(field, alpha_fn, n=2**15)
    return {"mass_area": mass_to_area(mean, 8.0), "flux": flux}


def passes(m):
    """The CI bounds for a correct current after the short run (300 steps of the paper network reach
    mass area ≈ 1.8·π/4 and axial flux −0.54…−0.77; the zero network gives ≈ 2.3·π/4 and about −0.37)."""
    ok_area = 0.95 * DISK_AREA < m["mass_area"] < 2.0 * DISK_AREA
    ok_flux = -1.1 < float(m["flux"].median()) < -0.5 and bool((m["flux"] < 0).all())
    return ok_area and ok_flux


@pytest.fixture(scope="module")
def trained_disk(tmp_path_factory):
    from conftest import compose_config

    out = tmp_path_factory.mktemp("disk")
    cfg = compose_config(CI_OVERRIDES, out)
    metrics = train(cfg)
    field, saved_cfg = load_field(out / "checkpoints" / "last.ckpt")
    return metrics, field, saved_cfg, out


def test_short_disk_run_meets_the_ci_bounds(trained_disk):
    metrics, field, cfg, out = trained_disk
    seg = Boundary.from_config(**cfg.boundary).segments()
    m = disk_checks(field, lambda x: biot_savart(x, seg))
    assert passes(m), m
    # The extracted mesh: flat, close to the disk, with about the right area (the rim and the short run
    # make it inexact; the benchmark reports the converged numbers).
    assert metrics["mean_distance"] < 0.03, metrics
    assert abs(metrics["mesh_area_rel_error"]) < 0.25, metrics
    assert (out / "surface" / "surface.png").stat().st_size > 10_000
    assert (out / "surface" / "mesh.ply").is_file()


@pytest.mark.parametrize("bug", ["zero network", "wrong sign", "missing alpha", "wrong scale"])
def test_ci_bounds_fail_for_a_wrong_current(trained_disk, bug):
    _, field, cfg, _ = trained_disk
    seg = Boundary.from_config(**cfg.boundary).segments()
    alpha = lambda x: biot_savart(x, seg)
    if bug == "zero network":
        m = disk_checks(lambda x, c: (x * 0).sum(-1), alpha)
    elif bug == "wrong sign":
        m = disk_checks(field, lambda x: -alpha(x))
    elif bug == "missing alpha":
        m = disk_checks(field, lambda x: 0 * x)
    else:
        m = disk_checks(field, lambda x: 10 * alpha(x))
    assert not passes(m), (bug, m)
