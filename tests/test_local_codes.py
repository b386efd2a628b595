"""Local codes of a shape space (model.local_resolution > 0): the trilinear lattice against exact answers (vertex
values, linear functions, its x-derivative), a zero lattice giving the global-code field exactly, the explicit ∇f
against autograd (RFF and grid decoders, in the loops' frame), dropout, and refusals of bad sizes."""

import math

import pytest
import torch

from deepcurrents.errors import ConfigError
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.models.grid import MultiResolutionGrid
from deepcurrents.models.local_codes import LocalCodeGrid
from deepcurrents.models.shape_space import ShapeSpaceField


def loops(n=20):
    s = torch.linspace(0, 2 * math.pi, n + 1, dtype=torch.float64)[:-1]
    a = torch.stack([0.2 * torch.cos(s), 0.12 * torch.sin(s), 0.03 * torch.sin(2 * s)], -1)
    b = torch.stack([0.3 + 0.05 * torch.cos(s), 0.1 + 0.08 * torch.sin(s), 0.2 + 0.02 * torch.cos(3 * s)], -1)
    return [a[None], b[None]]


def local_field(encoding=None, frame="none", **kw):
    torch.manual_seed(0)
    field = ShapeSpaceField(encoding or RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 2, 8, 8,
                            frame=frame, local_resolution=3, local_features=4, local_std=0.3, **kw).double()
    if frame == "loops":
        field.set_frame_template(torch.cat([lp[0] for lp in loops()]) + 0.01)
    return field


def test_the_lattice_is_exact_at_its_vertices_and_reproduces_a_linear_function():
    grid = LocalCodeGrid(4, 3, (-0.6, 0.6))
    torch.manual_seed(1)
    lattice = torch.randn(1, grid.size, dtype=torch.float64)
    vertices = grid.vertex_positions().double()
    values, _ = grid.interpolate(lattice, vertices[None])
    assert torch.allclose(values[0].double(), lattice.reshape(grid.vertices, 3), atol=1e-6)
    # A lattice holding a linear function a·x + b per feature interpolates it exactly, slope a everywhere inside.
    a = torch.tensor([[0.5, -1.0, 2.0], [1.5, 0.25, -0.75], [0.0, 0.0, 1.0]], dtype=torch.float64)  # (F, 3)
    b = torch.tensor([0.1, -0.2, 0.3], dtype=torch.float64)
    linear = (vertices @ a.t() + b).reshape(1, -1)
    x = torch.rand(1, 200, 3, dtype=torch.float64) * 1.1 - 0.55
    values, slopes = grid.interpolate(linear, x)
    assert torch.allclose(values[0].double(), x[0] @ a.t() + b, atol=1e-5)
    assert torch.allclose(slopes[0].double(), a.t().expand(200, 3, 3), atol=1e-5)


def test_the_lattice_slope_is_its_autograd_derivative_and_zero_outside_the_box():
    grid = LocalCodeGrid(3, 2, (-0.5, 0.5))
    lattice = torch.randn(2, grid.size)
    x = (torch.rand(2, 64, 3) - 0.5).requires_grad_(True)
    values, slopes = grid.interpolate(lattice, x)
    for f in range(2):
        (g,) = torch.autograd.grad(values[..., f].sum(), x, retain_graph=True)
        assert torch.allclose(g, slopes[..., f], atol=1e-5)
    outside = torch.tensor([[[0.9, 0.0, 0.0], [0.0, -2.0, 0.1]]])
    values, slopes = grid.interpolate(lattice[:1], outside)
    # along the clamped axis only: the first point is outside in x, the second in y
    assert torch.count_nonzero(slopes[0, 0, 0]) == 0 and torch.count_nonzero(slopes[0, 1, 1]) == 0
    assert torch.count_nonzero(slopes[0, 0, 1:]) > 0
    edge, _ = grid.interpolate(lattice[:1], outside.clamp(-0.5, 0.5))
    assert torch.allclose(values, edge)  # clamped to the box: constant outside


def test_a_zero_lattice_gives_the_global_code_field_exactly():
    field = local_field()
    torch.manual_seed(2)
    plain = ShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 2, 8, 8).double()
    plain.load_state_dict({k: v for k, v in field.state_dict().items() if k != "local_proj.weight"}
                          | {"codes.weight": field.codes.weight[:, :8]})
    z = 0.1 * torch.randn(1, 8, dtype=torch.float64)
    x = 0.4 * torch.randn(1, 40, 3, dtype=torch.float64)
    c_local = field.condition(torch.cat([z, torch.zeros(1, field.local_size, dtype=torch.float64)], -1), loops())
    c_plain = plain.condition(z, loops())
    f, g = field.value_and_input_grad(x, c_local, create_graph=False)
    f0, g0 = plain.value_and_input_grad(x, c_plain, create_graph=False)
    assert torch.equal(f, f0) and torch.equal(g, g0)
    lattice = 0.3 * torch.randn(1, field.local_size, dtype=torch.float64)
    f1 = field(x, field.condition(torch.cat([z, lattice], -1), loops()))
    assert (f1 - f).abs().max() > 1e-3  # and the lattice does change the field


@pytest.mark.parametrize("frame", ["none", "loops"])
@pytest.mark.parametrize("encoding", ["rff", "grid"])
def test_explicit_grad_with_local_codes_matches_autograd(encoding, frame):
    enc = (RandomFourierFeatures(3, 16, 2.0) if encoding == "rff"
           else MultiResolutionGrid(levels=3, features_per_level=2, base_resolution=4, max_resolution=16))
    if encoding == "grid":
        with torch.no_grad():
            enc.features.uniform_(-0.5, 0.5)
    field = local_field(enc, frame)
    code = field.codes.weight[:2].detach()
    two = [torch.cat([lp, lp + 0.02]) for lp in loops()]
    c = field.condition(code, two)
    x = 0.4 * torch.randn(2, 30, 3, dtype=torch.float64)
    f, g = field.value_and_input_grad(x, c, create_graph=True)
    xr = x.clone().requires_grad_(True)
    fr = field(xr, c)
    (gr,) = torch.autograd.grad(fr.sum(), xr, create_graph=True)
    assert torch.allclose(f, fr, atol=1e-10) and torch.allclose(g, gr, atol=1e-9)
    # and the parameter gradients of a loss on ∇f agree (the first-order graph of the explicit path is right)
    w = field.local_proj.weight
    (d_explicit,) = torch.autograd.grad(g.pow(2).sum(), w, retain_graph=True)
    (d_autograd,) = torch.autograd.grad(gr.pow(2).sum(), w)
    assert torch.allclose(d_explicit, d_autograd, atol=1e-8)


def test_local_dropout_drops_whole_vertices_in_training_only():
    field = local_field(local_dropout=0.5)
    codes = field.codes.weight.detach()[:2]
    field.train()
    torch.manual_seed(3)
    dropped = field.drop_local(codes)
    assert torch.equal(dropped[:, :8], codes[:, :8])  # the global code is never dropped
    lattice = dropped[:, 8:].reshape(2, field.local.vertices, 4)
    kept = lattice.abs().sum(-1) > 0
    assert 0.2 < kept.double().mean() < 0.8
    original = codes[:, 8:].reshape(2, field.local.vertices, 4)
    assert torch.allclose(lattice[kept], 2 * original[kept])
    field.eval()
    assert torch.equal(field.drop_local(codes), codes)


@pytest.mark.parametrize(("kw", "message"), [
    ({"local_resolution": -2}, "local_resolution=-2: must be a positive integer"),
    ({"local_resolution": 2.5}, "local_resolution=2.5: must be a positive integer"),
    ({"local_resolution": 100}, "local_resolution=100: at most 32 cells per axis"),
    ({"local_resolution": 4, "local_features": 0}, "local_features=0: must be a positive integer"),
    ({"local_resolution": 4, "local_dropout": 1.0}, r"local_dropout=1.0: must be in \[0, 1\)"),
    ({"local_resolution": 4, "local_std": -0.1}, "local_std=-0.1: must be >= 0"),
    ({"local_resolution": 4, "local_bounds": (0.5, -0.5)}, "local_bounds=.*needs lo < hi"),
])
def test_bad_local_code_settings_are_refused_naming_the_setting(kw, message):
    with pytest.raises((ConfigError, ValueError), match=message):
        ShapeSpaceField(RandomFourierFeatures(3, 8, 2.0), 8, 1, "softplus", 2, 1, 4, 4, **kw)


def test_a_code_of_the_wrong_size_is_refused_naming_both_sizes():
    field = local_field()
    with pytest.raises(ValueError, match=r"have 264 numbers \(8 global \+ 256 local\), got 8"):
        field.condition(torch.zeros(1, 8, dtype=torch.float64), loops())


@pytest.mark.long
def test_a_local_code_space_trains_evaluates_with_k_starts_and_a_noisy_fit_and_reloads(tmp_path, one_thread):
    from conftest import compose_config

    from deepcurrents.checkpoint import CheckpointError, load_field
    from deepcurrents.training import train
    from tests.test_shape_space import REPO, TINY, prepared_or_skip

    prepared_or_skip()
    overrides = ["exp=hands", f"paths.root_dir={REPO}", *TINY, "model.frame=loops", "model.local_resolution=2",
                 "model.local_features=2", "model.local_dropout=0.25", "eval.fit_starts=2", "eval.noisy_fits=1"]
    cfg = compose_config(overrides, tmp_path / "run")
    metrics = train(cfg)
    assert {"heldout3/chamfer_target_to_recon", "noisy3/chamfer_target_to_recon", "noisy/to_clean_fit"} <= set(metrics)
    assert metrics["noisy3/to_clean_fit"] == pytest.approx(metrics["noisy3/chamfer_target_to_recon"]
                                                           / metrics["heldout3/chamfer_target_to_recon"])
    assert (tmp_path / "run" / "surface" / "noisy3" / "comparison.png").is_file()
    ckpt = tmp_path / "run" / "checkpoints" / "last.ckpt"
    field, _ = load_field(ckpt)
    assert field.local is not None and field.codes.weight.shape == (3, 8 + 27 * 2)
    # a global-code run resuming from it is refused, naming the setting that differs
    plain = compose_config([o for o in overrides if not o.startswith("model.local")] + [f"ckpt_path={ckpt}"],
                           tmp_path / "plain")
    with pytest.raises(CheckpointError, match="trained with model.local_.*resuming would continue another problem"):
        train(plain)


@pytest.mark.parametrize(("override", "message"), [
    ("model.local_resolution=-1", ("model.local_resolution=-1: must be an integer in [0, 32] (cells per axis; 0: "
                                   "no local codes)")),
    ("model.local_resolution=1000", ("model.local_resolution=1000: must be an integer in [0, 32] (cells per axis; "
                                     "0: no local codes)")),
    ("model.local_features=0", "model.local_features=0: must be a positive integer"),
    ("model.local_dropout=1", ("model.local_dropout=1: must be a number in [0, 1) (the share of local-code "
                               "vertices dropped in training)")),
    ("model.local_std=-1", "model.local_std=-1: must be a non-negative finite number"),
    ("eval.fit_starts=0", "eval.fit_starts=0: must be a positive integer"),
    ("eval.noisy_fits=-1", "eval.noisy_fits=-1: must be a non-negative integer (0: none)"),
])
def test_bad_local_code_and_fit_values_are_one_line_before_anything_runs(make_config, override, message):
    from deepcurrents.errors import DeepCurrentsError
    from deepcurrents.validation import validate_config

    with pytest.raises(DeepCurrentsError) as e:
        validate_config(make_config(["exp=hands_local", override]))
    assert str(e.value) == message


@pytest.mark.parametrize(("override", "message"), [
    ("eval.fit_starts=5", "eval.fit_starts=5: at most 3 with 3 training codes and eval.fit_init=best_training"),
    ("eval.noisy_fits=2", "eval.noisy_fits=2: more than the 1 held-out meshes of eval.heldout_shapes"),
])
def test_fit_counts_the_data_cannot_meet_are_refused_before_training(tmp_path, override, message):
    from conftest import compose_config

    from deepcurrents.errors import ConfigError
    from deepcurrents.training import train
    from tests.test_shape_space import REPO, TINY, prepared_or_skip

    prepared_or_skip()
    cfg = compose_config(["exp=hands", f"paths.root_dir={REPO}", *TINY, "eval.fit_init=best_training", override],
                         tmp_path / "run")
    with pytest.raises(ConfigError, match=f"^{message}$"):
        train(cfg)
    assert not (tmp_path / "run" / "checkpoints").exists()
