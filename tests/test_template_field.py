"""The template shape space (model=shape_space_template): f = T(y + D(y | c)) + e(y | c). A zero deformation gives
the template, a constant one the template shifted (both to rounding); the loop correspondence against a known
displacement; autograd's current through it; refusals of designs it cannot be."""

import math

import pytest
import torch

from deepcurrents.current import evaluate_current
from deepcurrents.errors import ConfigError
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.models.template_field import TemplateShapeSpaceField


def loops(n=20):
    s = torch.linspace(0, 2 * math.pi, n + 1, dtype=torch.float64)[:-1]
    a = torch.stack([0.2 * torch.cos(s), 0.12 * torch.sin(s), 0.03 * torch.sin(2 * s)], -1)
    return [a[None]]


def template_field(**kw):
    torch.manual_seed(0)
    field = TemplateShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 1, 8, 8, frame="loops",
                                    deformation_frequencies=8, deformation_width=16, **kw).double()
    field.set_frame_template(loops()[0][0])
    return field


def test_a_zero_deformation_gives_the_template_exactly_and_a_constant_one_shifts_it():
    field = template_field()
    x = 0.4 * torch.randn(2, 30, 3, dtype=torch.float64)
    two = [lp.expand(2, -1, -1) for lp in loops()]
    c = field.condition(field.codes.weight[:2].detach(), two)  # loops at the template: the frame is the identity
    template = field.net(x)  # T reads points alone: the shape enters through D and e
    assert field.net.condition_dim == 0 and field.net.decoder.linears[0].in_features == field.net.encoding.out_dim
    # every shape starts as the template (to rounding: the Kabsch frame of the template's own loops is I ± 1e-16)
    assert torch.allclose(field(x, c), template, atol=1e-13, rtol=0)
    shift = torch.tensor([0.03, -0.02, 0.05], dtype=torch.float64)
    with torch.no_grad():
        field.deform.linears[-1].bias.copy_(torch.cat([shift, torch.tensor([0.1], dtype=torch.float64)]))
    assert torch.allclose(field(x, c), field.net(x + shift) + 0.1, atol=1e-12)


def test_loop_correspondence_is_the_squared_distance_of_the_carried_loops_to_the_mean_loops():
    field = template_field()
    batch = {"shape_index": torch.tensor([0]), "loops": loops()}
    assert float(field.loop_correspondence(batch)) == pytest.approx(0.0, abs=1e-20)  # D = 0, loops = the template
    shift = torch.tensor([0.03, -0.02, 0.05], dtype=torch.float64)
    with torch.no_grad():
        field.deform.linears[-1].bias[:3].copy_(shift)
    assert float(field.loop_correspondence(batch)) == pytest.approx(float(shift.pow(2).sum()), rel=1e-10)


def test_the_current_of_a_template_space_is_autograds_and_trains_the_deformation():
    field = template_field()
    with torch.no_grad():
        field.deform.linears[-1].weight.normal_(0, 0.1)
    x = 0.4 * torch.randn(1, 40, 3, dtype=torch.float64)
    c = field.condition(field.codes.weight[:1], loops())
    cs = evaluate_current(field, x, torch.zeros_like(x), c, create_graph=True)
    xr = x.clone().requires_grad_(True)
    (g,) = torch.autograd.grad(field(xr, c).sum(), xr)
    assert torch.allclose(cs.omega, g, atol=1e-12)
    cs.omega.norm(dim=-1).mean().backward()
    assert field.deform.linears[0].weight.grad.abs().sum() > 0 and field.codes.weight.grad.abs().sum() > 0


@pytest.mark.parametrize(("kw", "message"), [
    ({"frame": "none"}, "model.frame='none': a template shape space needs model.frame=loops"),
    ({"local_resolution": 2}, "local codes and a template shape space are two designs"),
    ({"deformation_layers": 0}, "model.deformation_layers=0: must be a positive integer"),
])
def test_designs_a_template_space_cannot_be_are_refused_in_one_line(kw, message):
    args = {"frame": "loops", "deformation_frequencies": 8}
    args.update(kw)
    with pytest.raises(ConfigError, match=message):
        TemplateShapeSpaceField(RandomFourierFeatures(3, 8, 2.0), 8, 1, "softplus", 2, 1, 4, 4, **args)


@pytest.mark.long
def test_a_template_space_trains_with_its_loop_term_evaluates_and_reloads(tmp_path, one_thread):
    from conftest import compose_config

    from deepcurrents.checkpoint import load_field
    from deepcurrents.training import train
    from tests.test_shape_space import REPO, TINY, prepared_or_skip

    prepared_or_skip()
    cfg = compose_config(["exp=hands", f"paths.root_dir={REPO}", *TINY, "model=shape_space_template",
                          "objective=shape_space", "+loss_weights.loop_correspondence=1.0", "logger=csv",
                          "trainer.log_every_n_steps=1"], tmp_path / "run")
    metrics = train(cfg)
    assert "heldout3/chamfer_target_to_recon" in metrics
    logged = list((tmp_path / "run" / "csv").rglob("metrics.csv"))  # the training log
    assert logged and "train/loop_correspondence" in logged[0].read_text().splitlines()[0]
    field, _ = load_field(tmp_path / "run" / "checkpoints" / "last.ckpt")
    assert isinstance(field, TemplateShapeSpaceField) and field.frame_template.numel() > 0


@pytest.mark.parametrize(("exp", "target"), [("hands_template", "template_field.TemplateShapeSpaceField"),
                                             ("hands_local", "shape_space.ShapeSpaceField")])
def test_the_composing_presets_validate_and_train_with_the_shape_space_objective(make_config, exp, target):
    from deepcurrents.validation import validate_config

    cfg = make_config([f"exp={exp}"])
    validate_config(cfg)
    assert cfg.model._target_ == f"deepcurrents.models.{target}"
    assert cfg.objective._target_ == "deepcurrents.objectives.ShapeSpaceObjective"
    assert (cfg.loss_weights.get("loop_correspondence") == 1.0) == (exp == "hands_template")
