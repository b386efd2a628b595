"""Shape spaces: the boundary encoder, the conditioned field, the §5.3 augmentation, the batches,
the experiment configs, a short `exp=hands` run, its checkpoint, and `src/interpolate.py`."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
import pytorch_lightning as pl
import torch
from conftest import TINY_SHAPE_SPACE
from omegaconf import OmegaConf

from deepcurrents.data.augmentation import AugmentParams, augment_vertices
from deepcurrents.data.minimal import step_generator
from deepcurrents.data.reconstruction import oriented_loops
from deepcurrents.geometry.loops import principal_axes, scale_loop
from deepcurrents.geometry.rotations import euler_rotation
from deepcurrents.models.boundary_encoder import BoundaryEncoder
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.models.shape_space import FixedCondition, ShapeSpaceField

REPO = Path(__file__).resolve().parents[1]
TINY = TINY_SHAPE_SPACE[1:]  # without its exp=hands


def prepared_or_skip(category="hands"):
    if not (REPO / "data" / "prepared" / category / "manifest.json").is_file():
        pytest.skip(f"data/prepared/{category} missing: run `python -m data_prep` (make prep)")


def tiny_field(num_shapes=3, num_loops=2, latent=8, channels=8, grad="explicit"):
    torch.manual_seed(0)
    return ShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", num_shapes, num_loops, latent,
                           channels, grad=grad).double()


# ---------------------------------------------------------------- the boundary encoder

def test_boundary_encoder_is_invariant_to_cyclic_shifts_and_sees_the_shape():
    torch.manual_seed(0)
    enc = BoundaryEncoder(32).double()
    loop = torch.randn(2, 20, 3, dtype=torch.float64)
    z = enc(loop)
    assert z.shape == (2, 32)
    for k in (1, 7, 19):
        assert torch.allclose(enc(torch.roll(loop, k, dims=1)), z, rtol=0, atol=1e-13)
    assert not torch.allclose(enc(loop.flip(1)[:, :, [1, 0, 2]] * 1.3), z, atol=1e-3)  # another curve, another code
    assert [c.kernel_size[0] for c in enc.convs] == [5, 3, 3] and all(c.padding_mode == "circular" for c in enc.convs)
    with pytest.raises(ValueError, match="odd"):
        BoundaryEncoder(8, (4, 3, 3))


def test_shape_space_field_condition_and_explicit_gradient_match_autograd():
    field = tiny_field()
    assert field.condition_dim == 8 + 2 * 8 and field.has_explicit_grad
    assert float(field.codes.weight.detach().std()) == pytest.approx(0.1, rel=0.3)
    batch = {"shape_index": torch.tensor([2, 0]),
             "loops": [torch.randn(2, 12, 3, dtype=torch.float64), torch.randn(2, 9, 3, dtype=torch.float64)]}
    c = field.encode_condition(batch)
    assert c.shape == (2, field.condition_dim)
    assert torch.equal(c[:, :8], field.codes.weight[[2, 0]])
    x = torch.rand(2, 50, 3, dtype=torch.float64) - 0.5
    f, g = field.value_and_input_grad(x, c, create_graph=True)
    xr = x.clone().requires_grad_(True)
    fr = field(xr, c)
    (gr,) = torch.autograd.grad(fr.sum(), xr, create_graph=True)
    assert torch.allclose(f, fr, atol=1e-12) and torch.allclose(g, gr, atol=1e-10)
    (g.square().sum() + f.sum()).backward()  # the explicit path trains codes and encoders
    assert field.codes.weight.grad[[0, 2]].abs().sum() > 0 and field.codes.weight.grad[1].abs().sum() == 0
    assert all(e.convs[0].weight.grad.abs().sum() > 0 for e in field.boundary_encoders)
    one = FixedCondition(field, c[:1])
    assert torch.allclose(one(x[0]), f[0], atol=1e-12)
    with pytest.raises(ValueError, match="2 boundary loops"):
        field.condition(field.codes.weight[:1], batch["loops"][:1])


# ---------------------------------------------------------------- the augmentation (§5.3)

def planar_rectangle(a=0.3, b=0.15, n=10):
    """A triangulated rectangle [-a, a] × [-b, b] at z = 0.1 with its (oriented) border loop."""
    xs, ys = np.linspace(-a, a, n + 1), np.linspace(-b, b, n + 1)
    vx, vy = np.meshgrid(xs, ys, indexing="ij")
    v = np.stack([vx.ravel(), vy.ravel(), np.full(vx.size, 0.1)], 1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    p, q, r, s = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    f = np.concatenate([np.stack([p, q, r], 1), np.stack([p, r, s], 1)])
    return v, f, oriented_loops(f)


def test_affine_loop_displacement_on_a_planar_mesh_is_carried_exactly():
    from data_prep.harmonic import harmonic_weights

    v, f, loops = planar_rectangle()
    w = torch.from_numpy(harmonic_weights(v, f, np.concatenate(loops)))
    V, L = torch.from_numpy(v), [torch.from_numpy(lp) for lp in loops]
    c, axes = principal_axes(V[L[0]])
    assert torch.allclose(axes[0].abs(), torch.tensor([1.0, 0, 0], dtype=torch.float64), atol=1e-12)  # long side
    s = torch.tensor([[1.12, 0.87]], dtype=torch.float64)
    angles, shift = torch.tensor([0.1, -0.15, 0.05], dtype=torch.float64), torch.tensor([0.03, -0.02, 0.04])
    out = augment_vertices(V, L, w, AugmentParams(angles, s, shift.double()))
    A = s[0, 0] * torch.outer(axes[0], axes[0]) + s[0, 1] * torch.outer(axes[1], axes[1]) + torch.outer(axes[2], axes[2])
    expected = (c + (V - c) @ A.t()) @ euler_rotation(angles).t() + shift.double()
    assert torch.allclose(out, expected, rtol=0, atol=1e-12)  # interior vertices too: linear precision
    assert torch.allclose(out[L[0]], (scale_loop(V[L[0]], s[0])) @ euler_rotation(angles).t() + shift.double(),
                          atol=1e-14)


def test_euler_angles_turn_about_x_then_y_then_z():
    """R = R_z(γ) R_y(β) R_x(α), as documented: a quarter turn about x takes e_y to e_z, then one about y takes e_z
    to e_x (composed the other way, e_y would end on e_z); each factor alone is the right-hand rotation."""
    q = math.pi / 2
    e = torch.eye(3, dtype=torch.float64)
    assert torch.allclose(euler_rotation(torch.tensor([q, q, 0.0], dtype=torch.float64)) @ e[1], e[0], atol=1e-12)
    assert torch.allclose(euler_rotation(torch.tensor([0.0, q, q], dtype=torch.float64)) @ e[2], e[1], atol=1e-12)
    for axis, (src, dst) in enumerate(((1, 2), (2, 0), (0, 1))):
        angles = torch.zeros(3, dtype=torch.float64)
        angles[axis] = q
        assert torch.allclose(euler_rotation(angles) @ e[src], e[dst], atol=1e-12), axis


def test_identity_augmentation_and_domain_clamp():
    from data_prep.harmonic import harmonic_weights

    v, f, loops = planar_rectangle()
    w = torch.from_numpy(harmonic_weights(v, f, np.concatenate(loops)))
    V, L = torch.from_numpy(v), [torch.from_numpy(lp) for lp in loops]
    assert torch.allclose(augment_vertices(V, L, w, AugmentParams.identity(1)), V, rtol=0, atol=1e-15)
    far = AugmentParams(torch.zeros(3, dtype=torch.float64), torch.ones(1, 2, dtype=torch.float64),
                        torch.tensor([5.0, 0.0, -5.0], dtype=torch.float64))
    out = augment_vertices(V, L, w, far, max_extent=0.5)
    assert float(out.abs().max()) <= 0.5 + 1e-12 and torch.allclose(out[:, 1], V[:, 1])


def test_batches_are_augmented_reproducible_and_their_loops_stay_loops(one_thread):
    prepared_or_skip()
    from deepcurrents.data.shape_space import ShapeSpaceData

    dm = ShapeSpaceData(root=REPO / "data" / "prepared", category="hands", num_shapes=3, shapes_per_batch=2,
                        points_per_shape=300, surface_points_per_shape=200)
    stream = dm.stream()
    b = stream.sample(step_generator(0, 5))
    assert b["points"].shape == (2, 300, 3) and b["surface_points"].shape == (2, 200, 3)
    assert b["segments"].shape == (2, 20, 2, 3) and b["loops"][0].shape == (2, 20, 3)
    assert b["shape_index"].dtype == torch.long and len(set(b["shape_index"].tolist())) == 2
    again = stream.sample(step_generator(0, 5))
    assert all(torch.equal(b[k], again[k]) for k in ("points", "segments", "surface_points", "shape_index"))
    other = stream.sample(step_generator(0, 6))
    assert not torch.equal(other["points"], b["points"])
    item = dm.items[int(b["shape_index"][0])]
    assert not torch.allclose(b["loops"][0][0], item["vertices"][item["loops"][0]], atol=1e-3)  # it moved
    # the augmented mesh: same faces, its border loops are the prepared loops, at the batch's loop positions
    g = step_generator(0, 5)
    torch.randperm(3, generator=g)
    t = stream.augmented(int(b["shape_index"][0]), g)
    (border,) = oriented_loops(t.faces.numpy())
    lp = item["loops"][0].numpy()
    k = int(np.flatnonzero(border == lp[0])[0])
    assert np.array_equal(np.roll(border, -k), lp)  # same cycle, same orientation
    assert torch.equal(t.vertices[item["loops"][0]], b["loops"][0][0])
    assert torch.allclose(b["segments"][0, :, 0], b["loops"][0][0])
    assert float(t.vertices.abs().max()) <= 0.6
    # the surface samples lie on the augmented mesh
    from deepcurrents.geometry.mesh_ops import closest_points_on_mesh

    d2, _, _ = closest_points_on_mesh(b["surface_points"][0].numpy(), t.vertices.numpy(), t.faces.numpy())
    assert d2.max() < 1e-10


def test_a_category_with_other_loops_is_a_clear_error():
    prepared_or_skip()
    from deepcurrents.data.shape_space import ShapeSpaceData, ShapeSpaceDataError

    with pytest.raises(ShapeSpaceDataError, match="num_loops"):
        ShapeSpaceData(root=REPO / "data" / "prepared", category="hands", num_shapes=2, num_loops=5)
    with pytest.raises(ShapeSpaceDataError, match="num_shapes"):
        ShapeSpaceData(root=REPO / "data" / "prepared", category="hands", num_shapes=1000)
    from deepcurrents.config.evaluation import ShapeSpaceEval
    from deepcurrents.errors import ConfigError

    with pytest.raises(ConfigError, match="^eval.fit_init='nearest': must be one of mean, best_training$"):
        ShapeSpaceEval(fit_init="nearest")
    with pytest.raises(ConfigError, match="^eval.fit_stepz: unknown setting; did you mean eval.fit_steps\\?"):
        ShapeSpaceEval.from_config({"fit_stepz": 3})


def test_a_fit_starts_at_the_mean_code_or_at_the_training_code_ranked_best():
    """With an objective whose value is |z − t|² (t a training code moved a little), the fit's first loss is
    exactly |mean − t|² from the mean and |δ|² from the best-ranked training code; the network stays frozen."""
    prepared_or_skip()
    from deepcurrents.code_fitting import fit_code, initial_codes
    from deepcurrents.data.prepared import PreparedCategory
    from deepcurrents.data.shape_space import ShapeSpaceStream

    field = tiny_field(num_shapes=5, num_loops=1)
    codes = field.codes.weight.detach().clone()
    delta = torch.full((8,), 1e-3, dtype=codes.dtype)
    target = codes[3] + delta

    def objective(_, batch):
        return {"distance": (batch["codes"] - target).pow(2).sum()}

    item = PreparedCategory(REPO / "data" / "prepared", "hands")[9]
    kw = {"points_per_step": 16, "surface_points_per_step": 16}
    stream = ShapeSpaceStream([item], 1, kw, augment=False, seed=0)
    assert torch.equal(initial_codes(field, stream, objective, "best_training")[0][0], codes[3])
    assert torch.allclose(initial_codes(field, stream, objective, "mean")[0][0], codes.mean(0))
    for init, first in (("mean", (codes.mean(0) - target).pow(2).sum()), ("best_training", delta.pow(2).sum())):
        _, history = fit_code(field, item, kw, steps=2, lr=1e-4, objective=objective, init=init)  # Adam: 1e-4 a step
        assert history[0] == pytest.approx(float(first), rel=1e-9) and history[1] < history[0]
    assert torch.equal(field.codes.weight, codes) and all(p.requires_grad for p in field.parameters())
    with pytest.raises(ValueError, match="fit init='nearest'"):
        initial_codes(field, stream, objective, "nearest")


# ---------------------------------------------------------------- configs and a short run

@pytest.mark.parametrize("exp,loops", [("hands", 1), ("heads", 1), ("feet", 1), ("torsos", 5)])
def test_paper_experiments_have_the_paper_settings(exp, loops, tmp_path):
    from conftest import compose_config

    cfg = compose_config([f"exp={exp}"], tmp_path)
    assert cfg.data.category == exp and cfg.data.num_loops == loops
    assert cfg.data.shapes_per_batch == 8 and cfg.data.points_per_shape == 4000
    assert cfg.trainer.max_steps == 300_000 and cfg.optimizer.lr == 4e-4
    assert cfg.scheduler.step_size == 60_000 and cfg.scheduler.gamma == 0.5
    assert cfg.model.latent_dim == 256 and cfg.model.boundary_channels == 256 and cfg.model.num_loops == loops
    assert cfg.model._target_ == "deepcurrents.models.shape_space.ShapeSpaceField"


@pytest.mark.parametrize("exp,loops", [("heads_cpu", 1), ("feet_cpu", 1), ("torsos_cpu", 5)])
def test_cpu_presets_of_other_categories_keep_the_hands_cpu_budget(exp, loops, tmp_path):
    from conftest import compose_config

    ref = compose_config(["exp=hands_cpu"], tmp_path / "hands")
    cfg = compose_config([f"exp={exp}"], tmp_path / exp)
    category = exp.removesuffix("_cpu")
    assert cfg.data.category == category and cfg.data.num_loops == cfg.model.num_loops == loops
    assert cfg.task_name == f"shape_space_{category}_cpu"
    for key in ("trainer.max_steps", "data.num_shapes", "data.points_per_shape", "model.width", "model.latent_dim",
                "optimizer.lr", "scheduler.step_size", "eval.heldout_shapes"):
        assert OmegaConf.select(cfg, key) == OmegaConf.select(ref, key), key


@pytest.mark.parametrize("exp,loops", [("hands_fast", 1), ("heads_fast", 1), ("feet_fast", 1), ("torsos_fast", 5)])
def test_fast_presets_are_the_paper_objective_plus_the_documented_departures(exp, loops, tmp_path):
    from conftest import compose_config

    cfg = compose_config([f"exp={exp}"], tmp_path / exp)
    category = exp.removesuffix("_fast")
    assert cfg.data.category == category and cfg.data.num_loops == cfg.model.num_loops == loops
    assert cfg.task_name == f"shape_space_{category}_fast" and cfg.budget.train_seconds == 7200
    assert cfg.scheduler._target_ == "deepcurrents.schedules.warmup_cosine" and "step_size" not in cfg.scheduler
    assert cfg.scheduler.total_seconds == cfg.budget.train_seconds
    assert cfg.objective._target_ == "deepcurrents.objectives.ShapeSpaceObjective" and cfg.objective.surface_loss
    assert cfg.data.interpolant_points > 0 and cfg.loss_weights.interpolant_mass > 0
    assert cfg.data.augment and cfg.data.rotation_deg == 10.0 and list(cfg.data.loop_scale) == [0.85, 1.15]
    off = compose_config([f"exp={exp}", "ablation=no_interpolant_mass"], tmp_path / f"{exp}_off")
    assert off.data.interpolant_points == 0
    paper = compose_config([f"exp={category}"], tmp_path / f"{exp}_paper")  # the published one is untouched
    assert paper.objective._target_ == "deepcurrents.objectives.ReconstructionObjective"
    assert paper.data.interpolant_points == 0 and paper.data.near_surface_fraction == 0 and paper.model.code_lr_scale == 1
    assert cfg.model.frame == "loops" and paper.model.frame == "none"
    assert cfg.eval.fit_init == "best_training" and paper.eval.fit_init == "mean"  # the paper starts at the mean
    # hands_fast is 4 x 128 (measured at 110 min); the other categories keep the 3 x 128 they were measured with
    assert (cfg.model.width, cfg.model.hidden_layers) == (128, 4 if exp == "hands_fast" else 3)


def _leaves(cfg, prefix=""):
    """Every leaf of a composed config as {dotted key: value}, interpolations left unresolved."""
    node = OmegaConf.to_container(cfg, resolve=False) if prefix == "" else cfg
    if isinstance(node, dict):
        return {k: v for key, sub in node.items() for k, v in _leaves(sub, f"{prefix}{key}.").items()}
    return {prefix.rstrip("."): node}


# What each preset on the shared 2-core recipe (conf/exp/shape_space_fast.yaml) writes over it, and nothing else.
RECIPE_OVERRIDES = {
    "hands_fast": {"model.hidden_layers"},
    "hands_local": {"model.hidden_layers", "model.local_resolution", "model.local_features", "model.local_dropout"},
    "heads_fast": {"data.category"},
    "feet_fast": {"data.category"},
    "torsos_fast": {"data.category"},  # its 5 loops: the prepared category's (data.num_loops: ${loops_of:...})
    "hands_demo": {"budget.train_seconds", "eval.heldout_shapes", "eval.fit_steps", "eval.code_usage_pairs"},
    "stitch_space": {"model.frame", "budget.train_seconds", "data.root", "data.category",
                     "data.num_shapes", "eval.heldout_shapes", "eval.code_usage_pairs", "eval.sharpness_samples",
                     "data.interpolant_points", "data.num_workers"},
}


@pytest.mark.parametrize("exp", sorted(RECIPE_OVERRIDES))
def test_presets_on_the_shared_recipe_change_only_what_they_write(exp, tmp_path):
    from conftest import compose_config

    recipe = _leaves(compose_config(["exp=shape_space_fast"], tmp_path))
    preset = _leaves(compose_config([f"exp={exp}"], tmp_path))
    assert set(preset) == set(recipe)
    changed = {k for k in recipe if preset[k] != recipe[k]} - {"task_name"}
    assert changed == RECIPE_OVERRIDES[exp]
    assert recipe["model.hidden_layers"] == 3 and recipe["task_name"] == "shape_space_fast"

@pytest.mark.long
def test_train_hands_then_reload_and_interpolate(tmp_path, one_thread, monkeypatch):
    prepared_or_skip()
    from conftest import compose_config

    from deepcurrents.checkpoint import load_field
    from deepcurrents.data.prepared import PreparedCategory
    from deepcurrents.training import train

    # in the loops' frame (model.frame=loops), so that its template travels through every script below
    cfg = compose_config(["exp=hands", f"paths.root_dir={REPO}", *TINY, "model.frame=loops"], tmp_path / "run")
    metrics = train(cfg)
    assert "chamfer_target_to_recon" in metrics and "heldout/chamfer_target_to_recon" in metrics
    assert metrics["heldout3/fit_loss_last"] < metrics["heldout3/fit_loss_first"]
    assert (tmp_path / "run" / "surface" / "shape0" / "comparison.png").is_file()
    field, saved = load_field(tmp_path / "run" / "checkpoints" / "last.ckpt")
    assert isinstance(field, ShapeSpaceField) and field.codes.num_embeddings == 3 and saved.data.category == "hands"
    assert field.frame == "loops" and field.frame_template.shape == (len(PreparedCategory(
        REPO / "data" / "prepared", "hands")[0]["loops"][0]), 3)
    from deepcurrents.code_fitting import fit_code

    before = {k: v.clone() for k, v in field.state_dict().items()}
    code, history = fit_code(field, PreparedCategory(REPO / "data" / "prepared", "hands")[5],
                             {"points_per_step": 64, "surface_points_per_step": 64}, steps=2)
    assert code.shape == (8,) and len(history) == 2 and all(p.requires_grad for p in field.parameters())
    assert all(torch.equal(before[k], v) for k, v in field.state_dict().items())  # the network stayed frozen
    spec = importlib.util.spec_from_file_location("interpolate_script", REPO / "src" / "interpolate.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    out = script.interpolate([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "a=0", "b=2", "grid=2",
                              "resolution=20", f"out={tmp_path / 'fig'}"])
    assert out["grid"].is_file() and out["strip"].is_file()
    from deepcurrents.errors import ConfigError

    spec = importlib.util.spec_from_file_location("fit_shape_script", REPO / "src" / "fit_shape.py")
    fit = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fit)
    m = fit.fit_shape([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "index=7", "steps=2",
                       "resolution=20", f"out={tmp_path / 'fit'}"])
    assert "chamfer_target_to_recon" in m and (tmp_path / "fit" / "comparison.png").is_file()
    with pytest.raises(ConfigError, match="held-out"):
        fit.fit_shape([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "index=1"])
    # a mesh file of another triangulation, size and placement: aligned, fitted, reported in its units
    import trimesh

    hand = PreparedCategory(REPO / "data" / "prepared", "hands")[7]
    v2, f2 = trimesh.remesh.subdivide(hand["vertices"].double().numpy(), hand["faces"].numpy())
    trimesh.Trimesh(10.0 * v2[:, [1, 0, 2]] * [1, 1, -1] + 3.0, f2, process=False).export(tmp_path / "scan.ply")
    m = fit.fit_shape([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", f"mesh={tmp_path / 'scan.ply'}",
                       "steps=2", "resolution=20", f"out={tmp_path / 'fit_scan'}"])
    assert m["alignment_scale"] == pytest.approx(0.1, rel=0.2) and m["alignment_error"] < 0.02
    assert m["chamfer_target_to_recon_user_units"] == pytest.approx(m["chamfer_target_to_recon"] / m["alignment_scale"])
    assert (tmp_path / "fit_scan" / "aligned.ply").is_file() and (tmp_path / "fit_scan" / "comparison.png").is_file()
    with pytest.raises(ConfigError, match="exactly one of index= and mesh="):
        fit.fit_shape([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "index=7", "mesh=x.ply"])
    # the shape-space measures from the checkpoint alone
    spec = importlib.util.spec_from_file_location("evaluate_shape_space", REPO / "src" / "evaluate_shape_space.py")
    ev = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ev)
    sm = ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "shapes=all",
                                  "heldout=none", "pairs=0:2", "resolution=20", "sharpness_samples=512",
                                  f"out={tmp_path / 'measures'}"])
    assert {"worst/chamfer_target_to_recon", "code_usage", "sharpness/train/mass_near_mesh_share",
            "pair0-2/cell_both_half/mass_near_mesh_share", "sharpness/interp/stray_area_share"} <= set(sm) and (tmp_path / "measures" / "summary.json").is_file()
    assert sm["worst/chamfer_target_to_recon"] >= sm["chamfer_target_to_recon"]
    assert 0 <= sm["stray_area_share"] <= sm["worst/stray_area_share"] < 1 and sm["components"] >= 1
    # level=surface meshes the training shapes at the mean of f over their own meshes, not over their loops
    ss = ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "shapes=0",
                                  "heldout=none", "pairs=none", "resolution=20", "sharpness_samples=0",
                                  "level=surface", f"out={tmp_path / 'measures_surface'}"])
    import hydra

    from deepcurrents.checkpoint import load_shape_space
    from deepcurrents.config.mesh import MeshSettings
    from deepcurrents.evaluation.reconstruction import level_points
    from deepcurrents.evaluation.shape_space import shape_condition

    field, cfg = load_shape_space(tmp_path / "run" / "checkpoints" / "last.ckpt")
    dm = hydra.utils.instantiate(cfg.data, num_workers=0)
    it = dm.items[0]
    on_mesh = level_points(MeshSettings(level="surface"), it["vertices"], it["faces"], it["loops"])
    with torch.no_grad():
        f = FixedCondition(field, shape_condition(dm, field, 0))(on_mesh.to(next(field.parameters())))
    assert ss["shape0/level"] == pytest.approx(float(f.mean()), rel=1e-4, abs=1e-6)
    assert math.isfinite(ss["shape0/level"]) and ss["shape0/level"] != sm["shape0/level"]
    assert "code_usage" not in ss and not any(k.startswith("pair") for k in ss)  # pairs=none: no code usage
    # fit_points=N: the held-out fit draws N current and N surface points per step, the run's others unchanged
    import deepcurrents.evaluation.shape_space as space_eval

    seen, original_fit = [], space_eval.fit_condition

    def recording_fit(field, item, sample_kw, *args, **kwargs):
        seen.append(sample_kw)
        return original_fit(field, item, sample_kw, *args, **kwargs)

    monkeypatch.setattr(space_eval, "fit_condition", recording_fit)
    fp = ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "shapes=none",
                                  "heldout=3", "pairs=none", "fit_steps=2", "fit_points=37", "resolution=20",
                                  "sharpness_samples=0", f"out={tmp_path / 'measures_fit_points'}"])
    assert len(seen) == 1 and (seen[0]["points_per_step"], seen[0]["surface_points_per_step"]) == (37, 37)
    assert {k: v for k, v in seen[0].items() if "points" not in k} == \
        {k: v for k, v in dm.sample_kw.items() if "points" not in k} and "heldout3/fit_loss_last" in fp
    # beside each fit, the nearest training mesh moved onto its loops (the lookup baseline), and their ratio
    from deepcurrents.shape_space_measures import lookup_baseline

    def flat(it):
        v = it["vertices"].double().numpy()
        return v, it["faces"].numpy(), np.concatenate([v[np.asarray(lp)] for lp in it["loops"]])

    v3, f3, l3 = flat(dm.category[3])
    lookup = lookup_baseline((v3, f3), l3, [flat(it) for it in dm.items], cfg.eval.samples)
    assert fp["heldout3/lookup_chamfer_target_to_recon"] == pytest.approx(lookup["lookup_chamfer_target_to_recon"])
    assert fp["heldout3/lookup_shape"] == lookup["lookup_shape"] and 0 <= lookup["lookup_shape"] < len(dm.items)
    assert fp["heldout/fit_to_lookup"] == pytest.approx(fp["heldout3/chamfer_target_to_recon"]
                                                        / fp["heldout3/lookup_chamfer_target_to_recon"])
    assert "heldout/lookup_shape" not in fp and "heldout/fit_to_lookup" in metrics  # also at the end of training
    # training loops that do not correspond to the held-out mesh's: the fit is reported without a baseline
    mesh_and_loops = space_eval._mesh_and_loops

    def fewer_loop_vertices(item):  # the held-out mesh's loops one vertex short
        v, f, loops = mesh_and_loops(item)
        return (v, f, loops[:-1]) if item["name"] == dm.category[3]["name"] else (v, f, loops)

    monkeypatch.setattr(space_eval, "_mesh_and_loops", fewer_loop_vertices)
    nb = ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "shapes=none",
                                  "heldout=3", "pairs=none", "fit_steps=2", "resolution=20", "sharpness_samples=0",
                                  f"out={tmp_path / 'measures_no_lookup'}"])
    assert "heldout3/chamfer_target_to_recon" in nb and not any("lookup" in k for k in nb)
    assert "heldout/fit_to_lookup" not in nb
    monkeypatch.setattr(space_eval, "_mesh_and_loops", mesh_and_loops)
    for bad in ("fit_points=0", "fit_points=-5", "fit_points=many"):
        with pytest.raises(ConfigError, match="fit_points"):
            ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", bad])
    with pytest.raises(ConfigError, match="^level='gamma': must be one of boundary, surface$"):
        ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "level=gamma"])
    with pytest.raises(ConfigError, match="pairs="):
        ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "pairs=0-2"])
    with pytest.raises(ConfigError, match=r"^eval.code_usage_pairs \[\[0, 9\]\]: each pair must be two different"):
        ev.evaluate_shape_space([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "pairs=0:9"])
    with pytest.raises(ConfigError, match="out of range"):
        script.interpolate([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "b=3"])
    with pytest.raises(ConfigError, match="unknown argument"):
        script.interpolate(["checkpoint=x"])
    with pytest.raises(ConfigError, match="category=heads: .* is a shape space of hands"):
        script.interpolate([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "category=heads"])
    with pytest.raises(ConfigError, match="category=feet: .* is a shape space of hands"):
        fit.fit_shape([f"ckpt={tmp_path / 'run' / 'checkpoints' / 'last.ckpt'}", "index=7", "category=feet"])


class ParamProbe(pl.Callback):
    """Writes each DDP process's parameters and first batch at the end of training."""

    def __init__(self, out):
        self.out, self.first = Path(out), None

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
        if self.first is None:
            self.first = batch["points"][0, :4].clone()

    def on_train_end(self, trainer, pl_module):
        torch.save({"state": {k: v.detach().clone() for k, v in pl_module.field.state_dict().items()},
                    "first": self.first}, self.out / f"rank{trainer.global_rank}.pt")


@pytest.mark.long
def test_ddp_two_cpu_processes_keep_codes_and_weights_in_sync(tmp_path):
    prepared_or_skip()
    from conftest import compose_config

    from deepcurrents.training import build

    cfg = compose_config(["exp=hands", f"paths.root_dir={REPO}", *TINY, "data.num_shapes=6", "eval.heldout_shapes=[]",
                          "trainer.max_steps=3", "trainer=ddp_cpu",
                          "trainer.enable_checkpointing=false", "~callbacks.checkpoint", "~callbacks.surface"],
                         tmp_path)
    datamodule, module, trainer = build(cfg)
    trainer.callbacks.append(ParamProbe(tmp_path))
    start = {k: v.clone() for k, v in module.field.state_dict().items()}
    trainer.fit(module, datamodule=datamodule)
    r0, r1 = (torch.load(tmp_path / f"rank{r}.pt") for r in (0, 1))
    assert all(torch.equal(r0["state"][k], r1["state"][k]) for k in start)  # codes, encoders, decoder
    assert not torch.equal(r0["state"]["codes.weight"], start["codes.weight"])  # and they trained
    assert not torch.equal(r0["first"], r1["first"])  # each process drew its own samples
