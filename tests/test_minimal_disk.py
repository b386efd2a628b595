"""A short disk run (CI size) held to the exact answer, with bounds that fail for a wrong current.

The exact minimal surface spanning a circle of radius 0.5 at z = 0 is the flat disk, area π/4. The run is the
fast preset's schedule (`exp=minimal_fast`: warm-up + cosine at lr 1e-3) over 600 steps, in fp32 on every machine,
with each of two networks: the preset's multiresolution grid (`model=grid_coarse`, 8 levels up to 128) and the
paper's RFF network (`model=paper`). Measured on an AMD EPYC: the grid meshes the disk to +0.10 % of its area at
mean distance 0.0052, mass-derived area 1.28·π/4, axial flux −0.83…−0.94 (units of 4π·scale); the paper's network to
+0.013 %, 0.0048, 1.38·π/4, −0.82…−0.92. The bounds below hold the mesh to 2 % and 0.01 and the current to a mass
area below 1.45·π/4 and a flux in (−1.05, −0.75); each is checked to *fail* for a zero network, a flipped α, a
missing α and α scaled by 2, by 1/2 and by 10, for both networks. `make test` trains the grid (seconds); the paper's
network (minutes of fp32 steps) runs in `make test-full`.
"""

import math

import pytest
import torch

from deepcurrents.checkpoint import load_field
from deepcurrents.current import mass_to_area
from deepcurrents.diagnostics import flux_through
from deepcurrents.evaluation.minimal import estimate_mean_density
from deepcurrents.geometry.biot_savart import biot_savart
from deepcurrents.geometry.curves import Boundary
from deepcurrents.training import train

# one worker runs this module: its module-scoped fixtures train once (pytest-xdist --dist loadgroup);
# a long unit, started first
pytestmark = [pytest.mark.xdist_group("minimal_disk"), pytest.mark.long]

DISK_AREA = math.pi / 4
STEPS = 600
# The fast preset's schedule; fp32 forced so that machines with AMX train the same numbers. The two networks are
# the preset's and §5.1's (`model=tiny` reaches only +62..98 % area error in 1000 steps: measured); the paper's
# takes ten times the grid's seconds, so it is a slow test.
NETWORKS = ("grid_coarse", pytest.param("paper", marks=pytest.mark.slow))
CI_OVERRIDES = ["exp=minimal_fast", "model.precision=fp32", "boundary=circle", f"trainer.max_steps={STEPS}",
                "mesh.resolution=64"]


def disk_checks(field, alpha_fn):
    """Mass-derived area and axial flux (in units of 4π·scale) of the current ∇f + alpha_fn."""
    feet = torch.tensor([[r * math.cos(t), r * math.sin(t), 0.0] for r in (0.0, 0.2, 0.35)
                         for t in (0.0, 2.0, 4.0)])
    flux = flux_through(field, alpha_fn, feet, torch.tensor([0.0, 0.0, 1.0]), 0.15)
    mean = estimate_mean_density(field, alpha_fn, n=2**15)
    return {"mass_area": mass_to_area(mean, 8.0), "flux": flux}


def passes(m):
    """The CI bounds for a correct current after the short run (measured: paper's network 1.38·π/4, flux
    −0.82…−0.92; the zero network 2.29·π/4 and −0.32, α × 1/2 1.49·π/4 and −0.69, α × 2 3.54·π/4 and −1.17;
    grid_coarse 1.28·π/4, −0.83…−0.94, α × 1/2 1.52·π/4 and −0.71, α × 2 3.46·π/4 and −1.19)."""
    ok_area = 0.95 * DISK_AREA < m["mass_area"] < 1.45 * DISK_AREA
    ok_flux = -1.05 < float(m["flux"].median()) < -0.75 and bool((m["flux"] < -0.7).all())
    return ok_area and ok_flux


@pytest.fixture(scope="module", params=NETWORKS)
def trained_disk(request, tmp_path_factory):
    from conftest import compose_config

    out = tmp_path_factory.mktemp(f"disk_{request.param}")
    cfg = compose_config([*CI_OVERRIDES, f"model={request.param}"], out)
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
    assert metrics["mean_distance"] < 0.01, metrics
    assert abs(metrics["mesh_area_rel_error"]) < 0.02, metrics
    assert (out / "surface" / "surface.png").stat().st_size > 10_000
    assert (out / "surface" / "mesh.ply").is_file()


@pytest.mark.parametrize("bug", ["zero network", "wrong sign", "missing alpha", "scale 10", "scale 2", "scale 1/2"])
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
        factor = {"scale 10": 10.0, "scale 2": 2.0, "scale 1/2": 0.5}[bug]
        m = disk_checks(field, lambda x: factor * alpha(x))
    assert not passes(m), (bug, m)
