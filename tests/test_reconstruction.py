"""Single-surface reconstruction: the metric, the boundary weights, the surface loss's orientation,
the mesh distances on exact cases, bad targets, and a short end-to-end run that must beat the untrained net."""

import importlib.util
import json
import math
from pathlib import Path

import igl
import numpy as np
import pytest
import torch
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from deepcurrents.config.experiments import experiment_names
from deepcurrents.config.objective import PAPER_SURFACE_MARGIN
from deepcurrents.current import EuclideanMetric
from deepcurrents.data.reconstruction import (
    ReconstructionDataError,
    ReconstructionStream,
    TargetSurface,
    load_target,
    oriented_loops,
)
from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE, biot_savart, loops_to_segments
from deepcurrents.geometry.mesh_ops import closest_points_on_mesh
from deepcurrents.mesh_comparison import boundary_error, compare_meshes, face_normals, sample_surface
from deepcurrents.objectives import ReconstructionObjective, surface_hinge
from deepcurrents.riemannian_metric import (
    AnisotropicMetric,
    boundary_weights,
    metric_normals,
    sample_weights,
)

REPO = Path(__file__).resolve().parents[1]


def prepared_or_skip(category):
    if not (REPO / "data" / "prepared" / category / "manifest.json").is_file():
        pytest.skip(f"data/prepared/{category} missing: run `python -m data_prep` (make prep)")


def grid_square(half=0.25, n=8, z=0.0):
    """A square [-half, half]² at height z, triangulated (2n² faces), normals +z."""
    xs = np.linspace(-half, half, n + 1)
    vx, vy = np.meshgrid(xs, xs, indexing="ij")
    v = np.stack([vx.ravel(), vy.ravel(), np.full(vx.size, z)], 1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return v, f


def target_of(v, f, name="square"):
    loops = oriented_loops(f)
    tri = v[f]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    return TargetSurface(name, torch.tensor(v, dtype=torch.float32), torch.tensor(f), torch.tensor(fn).float(),
                         [torch.from_numpy(lp) for lp in loops])


def disk_fan(radius=0.3, n=96):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([radius * np.cos(t), radius * np.sin(t), 0 * t], 1)])
    f = np.array([[0, 1 + i, 1 + (i + 1) % n] for i in range(n)], dtype=np.int64)
    return v, f


# ---------------------------------------------------------------- the metric (eq. 22)

def test_metric_kills_exactly_the_normal_component():
    g = torch.Generator().manual_seed(0)
    n = torch.nn.functional.normalize(torch.randn(500, 3, generator=g, dtype=torch.float64), dim=-1)
    w = torch.rand(500, generator=g, dtype=torch.float64) + 0.1
    t = torch.linalg.cross(n, torch.randn(500, 3, generator=g, dtype=torch.float64), dim=-1)  # tangent
    B = AnisotropicMetric.matrix(n, w)
    assert torch.allclose(B @ n[..., None], torch.zeros(500, 3, 1, dtype=torch.float64), atol=1e-14)
    assert torch.allclose((B @ t[..., None])[..., 0], w[:, None] * t, atol=1e-14)
    omega = 3.0 * n + t
    dens = AnisotropicMetric()(omega[None], {"metric_normals": n[None], "metric_weights": w[None]})[0]
    assert torch.allclose(dens, w * t.norm(dim=-1), atol=1e-13)
    # the pointwise density is |B ω| itself
    assert torch.allclose(dens, (B @ omega[..., None])[..., 0].norm(dim=-1), atol=1e-13)


def test_metric_uses_the_closest_face_normal_and_is_euclidean_beyond_the_border():
    v, f = grid_square()
    t = target_of(v, f)
    seg = t.segments()
    pts = torch.tensor([[0.0, 0.1, 0.2], [0.1, -0.2, -0.3],  # above / below the interior: n = +z
                        [0.4, 0.0, 0.1], [-0.3, -0.3, 0.0], [0.0, 0.26, -0.05]])  # beyond the border
    normals, on_boundary = metric_normals(pts, t.vertices, t.faces, t.face_normals, seg)
    assert on_boundary.tolist() == [False, False, True, True, True]
    assert torch.equal(normals[:2], torch.tensor([[0.0, 0.0, 1.0]] * 2))
    assert torch.equal(normals[2:], torch.zeros(3, 3))
    omega = torch.tensor([[0.3, -0.2, 5.0]] * 5)
    dens = AnisotropicMetric()(omega[None], {"metric_normals": normals[None]})[0]
    assert torch.allclose(dens[:2], torch.tensor([math.hypot(0.3, 0.2)] * 2))
    assert torch.allclose(dens[2:], omega[2:].norm(dim=-1))  # Euclidean: nothing projected


# ---------------------------------------------------------------- boundary weights (eq. 23)

def test_boundary_weights_match_the_formula():
    v, f = grid_square(half=0.25)
    seg = target_of(v, f).segments()
    d = torch.tensor([0.0, 0.05, 0.1, 0.2, 0.5])
    pts = torch.stack([0.25 + d, torch.zeros(5), torch.zeros(5)], 1)  # straight out of the edge x = 0.25
    sigma = 0.1
    assert torch.allclose(boundary_weights(pts, seg, sigma), torch.exp(-d**2 / (2 * sigma**2)), atol=1e-6)
    pts2 = torch.tensor([[0.0, 0.0, 0.3]])  # above the centre: d_Γ = sqrt(0.25² + 0.3²)
    assert torch.allclose(boundary_weights(pts2, seg, sigma), torch.tensor([math.exp(-(0.25**2 + 0.09) / 0.02)]))
    x = torch.rand(1000, 3) * 2 - 1
    w = sample_weights(x, seg, 0.5, sigma)
    assert torch.equal(w[500:], torch.ones(500))
    assert torch.allclose(w[:500], boundary_weights(x[:500], seg, sigma))
    assert (w[:500] < 1).all()
    assert torch.equal(sample_weights(x, seg, 0.0, sigma), torch.ones(1000))


# ---------------------------------------------------------------- surface loss (eq. 24) and orientation

def test_surface_hinge_is_zero_for_f_dropping_along_n_and_positive_when_flipped():
    def f_step(x, c=None):  # f drops by 0.05 across z = 0 within |z| ≲ 0.005: steep step along -z
        return -0.025 * torch.tanh(x[..., 2] / 0.005)

    g = torch.Generator().manual_seed(0)
    pts = torch.cat([torch.rand(1, 300, 2, generator=g) - 0.5, torch.zeros(1, 300, 1)], -1)
    n = torch.tensor([0.0, 0.0, 1.0]).expand(1, 300, 3)
    eps = torch.full((1, 300), 0.02)
    assert float(surface_hinge(f_step, pts, n, eps).max()) == 0.0
    flipped = surface_hinge(f_step, pts, -n, eps)
    drop = 0.05 * math.tanh(0.02 / 0.005)
    assert torch.allclose(flipped, torch.full_like(flipped, PAPER_SURFACE_MARGIN + drop), atol=1e-6)


def test_exact_current_of_a_disk_satisfies_the_surface_loss_with_the_data_orientation():
    """Ties α's sign convention to the hinge's: the exact current of a disk bounded by loops oriented like its
    faces is ω = ∇f + α = 0 off the disk, f = s·4π·scale·W (W the winding number); its f must drop along the
    face normals by the full jump 4π·scale > δ, so the surface loss is zero for the normals as stored."""
    v, f = disk_fan()
    t = target_of(v, f, "disk")
    assert torch.allclose(t.face_normals, torch.tensor([0.0, 0.0, 1.0]).expand_as(t.face_normals))
    seg = t.segments().double()

    def winding(x):
        return torch.from_numpy(igl.winding_number(v, f, np.ascontiguousarray(x.reshape(-1, 3).numpy(),
                                                                               dtype=np.float64))).reshape(x.shape[:-1])

    # the sign s for which ∇f = −α off the disk, by central differences at points away from it
    x = torch.tensor([[0.1, 0.05, 0.2], [-0.2, 0.3, -0.15], [0.45, 0.0, 0.05]], dtype=torch.float64)
    h = 1e-5
    grad_w = torch.stack([(winding(x + h * e) - winding(x - h * e)) / (2 * h) for e in torch.eye(3, dtype=x.dtype)], -1)
    alpha = biot_savart(x, seg)
    c = 4 * math.pi * BIOT_SAVART_SCALE
    s = 1.0 if float((c * grad_w + alpha).norm()) < float((c * grad_w - alpha).norm()) else -1.0
    assert float((s * c * grad_w + alpha).norm() / alpha.norm()) < 1e-3  # the exact current, to FD accuracy

    def f_exact(p, cond=None):
        return s * c * winding(p.double())

    pts = torch.tensor([[[0.05, 0.02, 0.0], [-0.1, 0.12, 0.0], [0.2, -0.1, 0.0]]], dtype=torch.float64)
    nrm = t.face_normals[:3].double()[None]
    eps = torch.full((1, 3), 0.02, dtype=torch.float64)
    assert float(surface_hinge(f_exact, pts, nrm, eps).max()) == 0.0
    assert float(surface_hinge(f_exact, pts, -nrm, eps).min()) > PAPER_SURFACE_MARGIN


def test_the_reconstruction_objective_vanishes_on_the_exact_current_and_not_without_alpha():
    """The objective the short reconstruction trains, on a batch of its own stream for a flat disk: its exact
    current f* = SCALE·Ω (α = −SCALE·∇Ω, so ω = ∇f* + α = 0 off the disk) gives a current term at fp64 rounding
    and no surface-loss hinge away from the rim; with α removed from the batch (its segments collapsed) the same f*
    costs E|B ∇f*| ≈ E|B α|, and with the normals flipped every hinge fires. A training objective that dropped α or
    flipped its sign could not pass this."""
    v, f = disk_fan()
    t = target_of(v, f, "disk")
    loop = t.vertices[t.loops[0]].double()  # the loop as points (loops hold vertex indices)
    b = ReconstructionStream(t, points_per_step=2000, surface_points_per_step=500, seed=3).sample(
        torch.Generator().manual_seed(3))
    b = {k: (x.double() if torch.is_tensor(x) and x.is_floating_point() else x) for k, x in b.items()}

    from test_biot_savart import _solid_angle

    def f_exact(x, cond=None):
        return BIOT_SAVART_SCALE * _solid_angle(x, loop)

    objective = ReconstructionObjective()
    exact = objective(f_exact, b)
    no_alpha = objective(f_exact, {**b, "segments": b["segments"][..., :1, :].expand_as(b["segments"]).contiguous()})
    flipped = objective(f_exact, {**b, "surface_normals": -b["surface_normals"]})
    assert float(exact["current"]) < 1e-6 * float(no_alpha["current"]), (exact, no_alpha)
    assert float(no_alpha["current"]) > 1e-4  # E|B α|: α is ~1e-3 / distance², over U
    rim = (b["surface_points"][0, :, :2].norm(dim=-1) > 0.25)  # Ω's smooth part varies fast near Γ
    hinge = surface_hinge(f_exact, b["surface_points"], b["surface_normals"], b["surface_eps"])[0]
    assert float(hinge[~rim].max()) == 0.0
    assert float(flipped["surface"]) > PAPER_SURFACE_MARGIN


def test_prepared_loops_are_oriented_like_the_faces():
    prepared_or_skip("hands")
    t = load_target(REPO / "data" / "prepared", "hands", 0)
    f = t.faces.tolist()
    directed = {(a, b) for tri in f for a, b in zip(tri, tri[1:] + tri[:1])}
    for lp in t.loops:
        lp = lp.tolist()
        assert all((a, b) in directed for a, b in zip(lp, lp[1:] + lp[:1]))


# ---------------------------------------------------------------- mesh distances on exact cases

def test_identical_meshes_have_zero_distance_and_unit_scores():
    v, f = grid_square()
    m = compare_meshes(v, f, v, f, n_samples=20000)
    assert m["chamfer_target_to_recon"] < 1e-9 and m["chamfer_recon_to_target"] < 1e-9
    assert m["fscore@0.01"] == 1.0
    assert m["normal_consistency"] == pytest.approx(1.0, abs=1e-12)
    b = boundary_error(v, f, loops_to_segments([torch.tensor(v)[torch.from_numpy(lp)] for lp in oriented_loops(f)]))
    assert b["boundary_error"] < 1e-9
    assert b["recon_border_length"] == pytest.approx(2.0)


@pytest.mark.parametrize("d", [0.005, 0.03])
def test_shifted_plane_has_chamfer_equal_to_the_shift(d):
    v, f = grid_square()
    m = compare_meshes(v, f, v + [0, 0, d], f, n_samples=20000)
    assert m["chamfer_target_to_recon"] == pytest.approx(d, rel=1e-9)
    assert m["chamfer_recon_to_target"] == pytest.approx(d, rel=1e-9)
    assert m["chamfer_symmetric"] == pytest.approx(d, rel=1e-9)
    assert m["fscore@0.01"] == (1.0 if d < 0.01 else 0.0)
    assert m["normal_consistency"] == pytest.approx(1.0, abs=1e-12)


def test_tilted_plane_has_normal_consistency_cos_angle():
    v, f = grid_square()
    a = 0.3
    rot = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    m = compare_meshes(v, f, v @ rot.T, f, n_samples=5000)
    assert m["normal_consistency"] == pytest.approx(math.cos(a), abs=1e-9)


def test_empty_reconstruction_gives_infinite_distances():
    v, f = grid_square()
    m = compare_meshes(v, f, np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    assert math.isinf(m["chamfer_target_to_recon"]) and m["fscore@0.01"] == 0.0


# ---------------------------------------------------------------- bad targets and the batch

def test_closed_or_oversized_targets_are_refused_and_fit_to_box_rescales(tmp_path):
    sphere = trimesh.creation.icosphere(2, radius=0.3)
    sphere.export(tmp_path / "sphere.ply")
    with pytest.raises(ReconstructionDataError, match="closed"):
        load_target(mesh_path=tmp_path / "sphere.ply")
    v, f = grid_square(half=0.8)
    trimesh.Trimesh(v, f, process=False).export(tmp_path / "big.ply")
    with pytest.raises(ReconstructionDataError, match="does not fit"):
        load_target(mesh_path=tmp_path / "big.ply")
    t = load_target(mesh_path=tmp_path / "big.ply", fit_to_box=True)
    assert float(t.vertices.abs().max()) == pytest.approx(0.49, abs=1e-6)
    assert len(t.loops) == 1 and len(t.loops[0]) == 32


def test_stream_batch_carries_metric_data_and_oriented_surface_samples():
    v, f = grid_square()
    t = target_of(v, f)
    stream = ReconstructionStream(t, points_per_step=400, surface_points_per_step=300, seed=1)
    b = stream.sample(torch.Generator().manual_seed(1))
    # samples depend on (seed, step) only: a stream started at step 2 continues the one started at 0
    it0, it2 = iter(stream), iter(ReconstructionStream(t, points_per_step=400, surface_points_per_step=300, seed=1,
                                                       start=2))
    third = [next(it0) for _ in range(3)][2]
    assert all(torch.equal(third[k], v) for k, v in next(it2).items())
    assert b["points"].shape == (1, 400, 3) and b["metric_normals"].shape == (1, 400, 3)
    assert b["surface_points"].shape == (1, 300, 3) and b["surface_eps"].shape == (1, 300)
    assert torch.equal(b["metric_weights"][0, 200:], torch.ones(200))
    assert (b["surface_points"][0, :, 2].abs() < 1e-6).all() and (b["surface_points"][0, :, :2].abs() <= 0.25).all()
    assert torch.equal(b["surface_normals"][0], torch.tensor([0.0, 0.0, 1.0]).expand(300, 3))
    assert ((b["surface_eps"] >= 0.0199) & (b["surface_eps"] <= 0.0201)).all()
    # the metric normal is +z exactly where the closest point is inside the square, 0 elsewhere
    p = b["points"][0]
    inside = (p[:, :2].abs() < 0.25).all(1)
    nz = b["metric_normals"][0].norm(dim=-1) > 0
    assert torch.equal(nz, inside)
    terms = ReconstructionObjective()(lambda x, c=None: x.sum(-1), b)
    assert set(terms) == {"current", "surface"} and all(torch.isfinite(v) for v in terms.values())
    # f = x + y + z rises by 2ε along the +z normals: every hinge is δ + 2ε, so the term is δ + 2 E[ε]
    assert float(terms["surface"]) == pytest.approx(0.01 + 2 * float(b["surface_eps"].mean()), rel=1e-5)


# ---------------------------------------------------------------- end to end

# A small prepared mesh (a foot, 2144 faces), a tiny network and a short constant-lr schedule: seconds of CPU.
E2E_OVERRIDES = ["exp=recon_hand_quick", "model=tiny", "data.category=feet", "trainer.max_steps=100",
                 "scheduler.step_size=1000", "optimizer.lr=3e-3", "data.points_per_step=1000",
                 "data.surface_points_per_step=1000", "eval.samples=10000", "mesh.resolution=48",
                 "callbacks.surface.every_n_steps=0", "callbacks.checkpoint.every_n_train_steps=50",
                 f"paths.root_dir={REPO}"]




@pytest.fixture
def one_thread():
    """A tiny network gains nothing from intra-op threads, and on a shared 2-core machine two threads per
    process were measured 100× slower (spin-waiting); one thread keeps this test at seconds either way."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def test_short_reconstruction_beats_the_untrained_network_and_writes_its_report(tmp_path, one_thread):
    prepared_or_skip("feet")
    import hydra
    from conftest import compose_config

    from deepcurrents.checkpoint import load_field
    from deepcurrents.evaluation import MeshSettings, evaluate_run
    from deepcurrents.training import train

    cfg = compose_config(E2E_OVERRIDES, tmp_path / "run")
    metrics = train(cfg)
    surface = tmp_path / "run" / "surface"
    saved = json.loads((surface / "metrics.json").read_text())
    assert saved["target"] == "feet/anny_0000"
    assert (surface / "metrics.csv").read_text().startswith("target,")
    assert (surface / "comparison.png").stat().st_size > 20_000
    field, saved_cfg = load_field(tmp_path / "run" / "checkpoints" / "last.ckpt")
    untrained = hydra.utils.instantiate(saved_cfg.model)
    dm = hydra.utils.instantiate(saved_cfg.data)
    before = evaluate_run(dm, untrained, None, mesh=MeshSettings(resolution=48), evaluation=saved_cfg.eval)
    after = evaluate_run(dm, field, None, mesh=MeshSettings(resolution=48), evaluation=saved_cfg.eval)
    assert after["chamfer_target_to_recon"] == pytest.approx(metrics["chamfer_target_to_recon"], rel=1e-6)
    # The untrained level set fills the box (Σ→Σ* is already small against it, Σ*→Σ is large): both must drop.
    assert after["chamfer_symmetric"] < 0.3 * before["chamfer_symmetric"], (before, after)
    assert after["chamfer_target_to_recon"] < 0.85 * before["chamfer_target_to_recon"], (before, after)
    assert after["fscore@0.01"] > before["fscore@0.01"] + 0.1, (before, after)
    assert after["oriented_normal_consistency"] > 0.5, after  # ω points against the face normals
    # the exported mesh is oriented like the target (its faces turned along −ω, not marching cubes' winding)
    recon = trimesh.load(surface / "mesh.ply", process=False)
    y, face = sample_surface(dm.target.vertices.numpy(), dm.target.faces.numpy(), 5000)
    _, rface, _ = closest_points_on_mesh(y, recon.vertices, recon.faces)
    signed = (face_normals(recon.vertices, recon.faces)[rface] * dm.target.face_normals.numpy()[face]).sum(1)
    assert signed.mean() > 0.5, signed.mean()
    # src/evaluate.py needs the checkpoint only
    spec = importlib.util.spec_from_file_location("evaluate_script", REPO / "src" / "evaluate.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    again = script.evaluate([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", f"out={tmp_path / 'ev'}",
                             "resolution=48"])
    assert again["chamfer_symmetric"] == pytest.approx(after["chamfer_symmetric"], rel=1e-6)
    assert (tmp_path / "ev" / "comparison.png").is_file() and (tmp_path / "ev" / "metrics.json").is_file()


ABLATIONS = {"full": {}, "no_rff": {"model.encoding._target_": "deepcurrents.models.fourier.IdentityEncoding"},
             "no_surface_loss": {"objective.surface_loss": False},
             "no_boundary_weighting": {"data.boundary_weighted_fraction": 0.0},
             "relu": {"model.activation": "relu"}}


@pytest.mark.parametrize("ablation", list(ABLATIONS))
def test_each_ablation_changes_exactly_its_setting(ablation, tmp_path):
    from conftest import compose_config
    from omegaconf import OmegaConf

    full = compose_config(["exp=recon_hand"], tmp_path)
    cfg = compose_config(["exp=recon_hand", f"ablation={ablation}"], tmp_path)
    assert cfg.trainer.max_steps == 10000 and cfg.scheduler.step_size == 2000 and cfg.optimizer.lr == 1e-3
    assert cfg.data.points_per_step == 4000 and cfg.data.surface_points_per_step == 4000
    for key, value in ABLATIONS[ablation].items():
        assert OmegaConf.select(cfg, key) == value
        assert OmegaConf.select(full, key) != value
    sweep = (REPO / "sweeps" / "ablation_recon.yaml").read_text()
    assert ablation in sweep.split("ablation:")[-1]


@pytest.mark.parametrize("ablation", list(ABLATIONS))
def test_each_ablation_of_the_fast_preset_builds_its_network(ablation, tmp_path):
    """The fast preset's network is the grid with coarse-to-fine levels (model=grid_c2f); an ablation that
    replaces the encoding must replace the grid's settings too, not leave them for a class that has no such
    argument, and `model=paper` must give back exactly the paper's RFF network."""
    import hydra
    from conftest import compose_config
    from omegaconf import OmegaConf

    from deepcurrents.models.grid import MultiResolutionGrid

    cfg = compose_config(["exp=recon_hand_fast", f"ablation={ablation}"], tmp_path)
    for key, value in ABLATIONS[ablation].items():
        assert OmegaConf.select(cfg, key) == value
    field = hydra.utils.instantiate(cfg.model)
    grids = [m for m in field.modules() if isinstance(m, MultiResolutionGrid)]
    if ablation == "no_rff":
        assert not grids and "coarse_to_fine_steps" not in cfg.model.encoding
    else:
        assert len(grids) == 1 and grids[0].coarse_to_fine_steps == 2000
    paper = compose_config(["exp=recon_hand"], tmp_path).model
    back = compose_config(["exp=recon_hand_fast", "model=paper"], tmp_path).model
    assert {k: v for k, v in OmegaConf.to_container(back).items() if k != "precision"} == \
        {k: v for k, v in OmegaConf.to_container(paper).items() if k != "precision"}


RECON_EXPERIMENTS = [e for e in experiment_names(REPO / "conf") if e.startswith("recon_")]


@pytest.mark.parametrize("exp", RECON_EXPERIMENTS)
def test_every_reconstruction_experiment_builds(exp, tmp_path):
    from conftest import compose_config

    from deepcurrents.training import build

    cfg = compose_config([f"exp={exp}", f"paths.root_dir={REPO}"], tmp_path)
    prepared_or_skip(cfg.data.category)
    datamodule, module, _ = build(cfg)
    assert datamodule.target.name.startswith(cfg.data.category + "/")
    batch = next(iter(datamodule.train_dataloader()))
    n, m = (4000, 4000) if not exp.endswith("_fast") else (cfg.data.points_per_step, cfg.data.surface_points_per_step)
    assert batch["points"].shape == (1, n, 3) and batch["surface_points"].shape == (1, m, 3)
    assert isinstance(module.objective, ReconstructionObjective)
    assert module.objective.surface_loss


def test_evaluate_names_the_application_of_a_checkpoint(tmp_path, capsys, one_thread):
    from conftest import compose_config

    from deepcurrents.errors import ConfigError
    from deepcurrents.training import train

    cfg = compose_config(["model=tiny", "trainer.max_steps=2", "data.points_per_step=256", "mesh.resolution=24",
                          "mesh.mass_samples=1024"], tmp_path / "disk")
    train(cfg)
    spec = importlib.util.spec_from_file_location("evaluate_script", REPO / "src" / "evaluate.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    metrics = script.evaluate([f"ckpt={tmp_path / 'disk' / 'checkpoints' / 'last.ckpt'}", "resolution=24",
                               "mass_samples=1024"])
    assert "a checkpoint of a minimal surface run" in capsys.readouterr().out
    assert "mesh_area" in metrics and "chamfer_target_to_recon" not in metrics
    with pytest.raises(ConfigError, match="unknown argument"):
        script.evaluate(["checkpoint=x.ckpt"])
    from deepcurrents.checkpoint import load_shape_space  # interpolate / fit_shape name what a checkpoint is

    with pytest.raises(ConfigError, match="not a shape-space checkpoint .its model is deepcurrents.models.field.build_field"):
        load_shape_space(tmp_path / "disk" / "checkpoints" / "last.ckpt")


# ---------------------------------------------------------------- property tests: malformed target files



@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".ply", ".obj", ".off", ".stl"]))
def test_a_malformed_target_file_gives_only_the_projects_error(tmp_path, data, suffix):
    path = tmp_path / f"target{suffix}"
    path.write_bytes(data)
    try:
        target = load_target(mesh_path=path)
    except ReconstructionDataError as err:
        assert str(path.stem) in str(err)
    else:
        assert target.loops and target.faces.shape[1] == 3


_coord = st.one_of(st.floats(-0.6, 0.6), st.sampled_from([float("nan"), float("inf"), 1e9]))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(verts=st.lists(st.tuples(_coord, _coord, _coord), min_size=0, max_size=8),
       faces=st.lists(st.tuples(*(st.integers(-2, 9),) * 3), min_size=0, max_size=8),
       fit=st.booleans())
def test_an_obj_with_bad_numbers_or_indices_gives_only_the_projects_error(tmp_path, verts, faces, fit):
    """OBJ text that parses but is wrong: NaN / huge coordinates, out-of-range or repeated indices, no faces,
    closed or non-manifold pieces. The loader either returns a usable target or says what is wrong."""
    path = tmp_path / "target.obj"
    lines = [f"v {x} {y} {z}" for x, y, z in verts] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    try:
        target = load_target(mesh_path=path, fit_to_box=fit)
    except ReconstructionDataError as err:
        assert "target" in str(err)
    else:
        assert target.loops and torch.isfinite(target.vertices).all()
        assert float(target.vertices.abs().max()) <= 0.5


def _hinge_case(cdim, batch=None, n=200):
    """A small explicit-mode field, surface samples with about half the hinges active, and the dense
    reference hinge evaluated by the plain autograd path (grad_mode="autograd": concatenated condition)."""
    from deepcurrents.models.field import build_field
    from deepcurrents.models.fourier import RandomFourierFeatures

    torch.manual_seed(0)
    field = build_field(RandomFourierFeatures(3, 16, 2.0, seed=0), 24, 2, "softplus", cdim).double()
    g = torch.Generator().manual_seed(3)
    batch = batch or (3 if cdim else 1)
    pts = torch.rand(batch, n, 3, generator=g, dtype=torch.float64) - 0.5
    nrm = torch.nn.functional.normalize(torch.randn(batch, n, 3, generator=g, dtype=torch.float64), dim=-1)
    eps = torch.full((batch, n), 0.02, dtype=torch.float64)
    cond = torch.randn(batch, cdim, generator=g, dtype=torch.float64).requires_grad_() if cdim else None
    off = eps[..., None] * nrm

    def dense(margin, cond=cond, pts=pts, off=off):
        field.grad_mode = "autograd"
        try:
            return torch.relu(margin - field(pts - off, cond) + field(pts + off, cond))
        finally:
            field.grad_mode = "explicit"

    with torch.no_grad():  # about half the points active; no point's gap at 0, where relu's slope jumps
        drops = (field(pts - off, cond) - field(pts + off, cond)).flatten().sort().values
        k = len(drops) // 2
        margin = float(drops[k] + drops[k + 1]) / 2
    return field, pts, nrm, eps, cond, margin, dense


def _assert_same_value_and_grads(a, b, params):
    torch.testing.assert_close(a, b, rtol=1e-12, atol=1e-14)
    w = torch.linspace(0.5, 2.0, a.numel(), dtype=a.dtype).reshape(a.shape)
    for ga, gb in zip(torch.autograd.grad((w * a).sum(), params), torch.autograd.grad((w * b).sum(), params)):
        torch.testing.assert_close(ga, gb, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("screen", [True, False])
@pytest.mark.parametrize("cdim", [0, 5])
def test_surface_hinge_with_a_graph_only_at_active_points_equals_the_dense_hinge(cdim, screen):
    """The hinge re-evaluates only its active points with a graph; value and gradients (parameters and
    condition) must equal differentiating every point by plain autograd, for a mix of active and inactive."""
    field, pts, nrm, eps, cond, margin, dense = _hinge_case(cdim)
    params = list(field.parameters()) + ([cond] if cond is not None else [])
    hinge, ref = surface_hinge(field, pts, nrm, eps, margin, cond, screen=screen), dense(margin)
    active = ref > 0
    assert 0.3 < float(active.double().mean()) < 0.7
    assert torch.equal(hinge == 0, ~active)
    _assert_same_value_and_grads(hinge, ref, params)
    if not cdim:  # unbatched points, as a single-surface caller may pass them
        flat = surface_hinge(field, pts[0], nrm[0], eps[0], margin, screen=screen)
        _assert_same_value_and_grads(flat, dense(margin)[0], params)
    else:  # one conditioned shape given unbatched, and a (1, C) condition shared by every item
        one = surface_hinge(field, pts[1], nrm[1], eps[1], margin, cond[1:2], screen=screen)
        _assert_same_value_and_grads(one, dense(margin, cond[1:2], pts[1:2], (eps[..., None] * nrm)[1:2])[0], params)
        shared = surface_hinge(field, pts, nrm, eps, margin, cond[:1], screen=screen)
        _assert_same_value_and_grads(shared, dense(margin, cond[:1]), params)


def test_reconstruction_objective_screens_once_few_hinges_are_active_with_the_same_loss():
    field, pts, nrm, eps, _, margin, dense = _hinge_case(0)
    objective = ReconstructionObjective(metric=EuclideanMetric(), margin=margin)
    batch = {"points": pts, "segments": torch.zeros(1, 1, 2, 3, dtype=torch.float64), "surface_points": pts,
             "surface_normals": nrm, "surface_eps": eps}
    params = list(field.parameters())
    for _ in range(2):  # 1st step: all assumed active, dense; 2nd: about half were active, screened
        share_before = objective.active_share
        surface = objective(field, batch)["surface"]
        _assert_same_value_and_grads(surface, dense(margin).mean(), params)
    assert share_before < 2 / 3
    assert objective.active_share == pytest.approx(float((dense(margin) > 0).double().mean()))


def test_surface_hinge_passes_nan_on_and_accepts_no_points():
    field, pts, nrm, eps, _, margin, _ = _hinge_case(0)
    pts = pts.clone()
    pts[0, 7] = float("nan")
    hinge = surface_hinge(field, pts, nrm, eps, margin)
    assert torch.isnan(hinge[0, 7]) and torch.isnan(hinge.mean())  # the non-finite guard must see it
    assert torch.isfinite(torch.cat([hinge[0, :7], hinge[0, 8:]])).all()
    empty = surface_hinge(field, pts[:, :0], nrm[:, :0], eps[:, :0], margin)
    assert empty.shape == (1, 0)


def test_a_prepared_mesh_index_out_of_range_is_one_error_naming_the_range():
    prepared_or_skip("hands")
    from deepcurrents.data.prepared import PreparedCategory

    n = len(PreparedCategory(REPO / "data" / "prepared", "hands"))
    for index in (n, -1):
        with pytest.raises(ReconstructionDataError, match=rf"data.index={index}: hands under .* has meshes 0..{n - 1}"):
            load_target(REPO / "data" / "prepared", "hands", index)
