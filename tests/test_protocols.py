"""The field / encoding protocols (models/base.py), the evaluator of each application (evaluation/), the mesh
settings read from the config, and checkpoints naming classes that have moved."""

import pytest
import torch
from torch import nn

from deepcurrents.errors import ConfigError
from deepcurrents.models.base import ConditionedField, ExplicitEncoding, Field
from deepcurrents.models.field import build_field
from deepcurrents.models.fourier import IdentityEncoding, RandomFourierFeatures
from deepcurrents.models.grid import MultiResolutionGrid
from deepcurrents.models.shape_space import FixedCondition, ShapeSpaceField


def _rff():
    return RandomFourierFeatures(3, 8, 1.0, seed=0)


def test_every_field_of_the_project_is_a_field_and_the_shape_space_a_conditioned_one():
    space = ShapeSpaceField(_rff(), 16, 2, "softplus", num_shapes=2, num_loops=1, latent_dim=4,
                            boundary_channels=4)
    cond = space.condition(space.codes.weight[:1], [torch.randn(1, 12, 3)])
    fields = [build_field(_rff(), 16, 2, "softplus"), build_field(IdentityEncoding(3), 16, 2, "softplus"),
              build_field(MultiResolutionGrid(levels=2, base_resolution=4, max_resolution=8, log2_table_size=8), 16, 2, "softplus"),
              space, FixedCondition(space, cond)]
    assert all(isinstance(f, Field) for f in fields)
    assert isinstance(space, ConditionedField) and not isinstance(fields[0], ConditionedField)
    assert not isinstance(nn.Linear(3, 1), Field)  # a module without the protocol is not one


def test_rff_and_grid_are_explicit_encodings_and_identity_takes_the_autograd_path():
    grid = MultiResolutionGrid(levels=2, base_resolution=4, max_resolution=8, log2_table_size=8)
    assert isinstance(_rff(), ExplicitEncoding) and isinstance(grid, ExplicitEncoding)
    assert not isinstance(IdentityEncoding(3), ExplicitEncoding)
    assert build_field(_rff(), 16, 2, "softplus").has_explicit_grad
    assert build_field(grid, 16, 2, "softplus").has_explicit_grad
    assert not build_field(IdentityEncoding(3), 16, 2, "softplus").has_explicit_grad


class WrappedRFF(nn.Module):
    """A new encoding written against the protocol only (not a RandomFourierFeatures): it delegates."""

    def __init__(self):
        super().__init__()
        self.inner = _rff()
        self.out_dim = self.inner.out_dim

    def forward(self, x):
        return self.inner(x)

    def mlp_value(self, field, x, condition=None, mm_dtype=None):
        return self.inner.mlp_value(field, x, condition, mm_dtype)

    def mlp_value_and_grad(self, field, x, condition=None, mm_dtype=None):
        return self.inner.mlp_value_and_grad(field, x, condition, mm_dtype)


def test_a_new_explicit_encoding_plugs_into_the_fast_path_and_matches_autograd():
    torch.manual_seed(0)
    field = build_field(WrappedRFF(), 16, 2, "softplus").double()
    assert field.has_explicit_grad
    x = torch.rand(64, 3, dtype=torch.float64) * 2 - 1
    f, g = field.value_and_input_grad(x)
    xr = x.clone().requires_grad_(True)
    ref = field.decoder(field.encoding(xr)).squeeze(-1)  # the plain forward, differentiated by autograd
    (g_ref,) = torch.autograd.grad(ref.sum(), xr)
    assert torch.allclose(f, ref, atol=1e-12) and torch.allclose(g, g_ref, atol=1e-10)


def test_each_application_has_its_evaluator_and_an_unknown_datamodule_is_one_clear_error():
    from deepcurrents import applications, evaluation
    from deepcurrents.data.minimal import MinimalSurfaceData
    from deepcurrents.data.planar import PlanarPairData
    from deepcurrents.evaluation import evaluator_for
    from deepcurrents.evaluation.minimal import evaluate_minimal
    from deepcurrents.evaluation.planar import evaluate_planar

    assert evaluator_for(MinimalSurfaceData({"name": "circle"})) is evaluate_minimal
    assert evaluator_for(PlanarPairData()) is evaluate_planar

    class MyData:
        pass

    with pytest.raises(ConfigError, match="no application is registered for datamodule MyData"):
        evaluator_for(MyData())

    def mine(dm, field, out_dir=None, title="", mesh=None, evaluation=None):
        return {"mine": 1.0}

    here = f"{__name__}.{MyData.__qualname__}"
    globals()["_mine"] = mine  # the registry names its evaluator by import path
    for reads in (False, True):
        app = applications.register(applications.Application(
            "mine", (here,), f"{__name__}._mine", None, reads_prune_relative=reads))
        try:
            assert evaluation.evaluate_run(MyData(), None) == {"mine": 1.0}
            faint = evaluation.MeshSettings(prune_relative=0.5)
            if reads:
                assert evaluation.evaluate_run(MyData(), None, mesh=faint) == {"mine": 1.0}
            else:
                with pytest.raises(ConfigError, match=r"mesh.prune_relative=0.5: .* this is a MyData run; use 0"):
                    evaluation.evaluate_run(MyData(), None, mesh=faint)
        finally:
            applications.unregister(app)
    with pytest.raises(ConfigError, match="no application is registered"):
        evaluator_for(MyData())


def test_a_subclass_of_a_registered_datamodule_is_its_application_and_every_record_loads():
    from deepcurrents import applications
    from deepcurrents.data.reconstruction import ReconstructionData

    class MyReconstruction(ReconstructionData):
        pass

    assert applications.of_datamodule(MyReconstruction.__new__(MyReconstruction)).name == \
        "single-surface reconstruction"
    assert applications.of_target("deepcurrents.data.reconstruction.BodyPartData").reads_prune_relative
    for app in applications.APPLICATIONS:  # every import path of the registry resolves
        assert callable(app.load_evaluator())
        for target in app.datamodules:
            applications._load(target)


def test_the_relative_pruning_is_refused_before_anything_is_written_by_every_evaluator_but_reconstructions(tmp_path):
    from deepcurrents import applications, evaluation
    from deepcurrents.data.minimal import MinimalSurfaceData
    from deepcurrents.data.planar import PlanarPairData

    readers = [app.name for app in applications.APPLICATIONS if app.reads_prune_relative]
    assert readers == ["single-surface reconstruction"]
    faint = evaluation.MeshSettings(prune_relative=0.25)
    for data in (MinimalSurfaceData({"name": "circle"}), PlanarPairData()):
        out = tmp_path / type(data).__name__
        with pytest.raises(ConfigError, match=rf"prune_relative=0.25: .* {type(data).__name__} run; use 0"):
            evaluation.evaluate_run(data, None, out, mesh=faint)
        assert not out.exists()


def test_mesh_settings_are_the_configs_mesh_group_with_named_defaults(make_config):
    from omegaconf import OmegaConf

    from deepcurrents.evaluation import DEFAULT_MESH, MeshSettings

    cfg = make_config(["mesh.resolution=128", "mesh.mass_samples=262144"])  # the tests' overrides undone
    assert MeshSettings.from_config(cfg.mesh) == DEFAULT_MESH
    assert MeshSettings.from_config(OmegaConf.create({"resolution": 64}), resolution=None).resolution == 64
    assert MeshSettings.from_config({}, resolution=32, adaptive=True) == MeshSettings(resolution=32, adaptive=True)
    with pytest.raises(ConfigError, match=r"mesh.resolutoin: unknown setting; did you mean mesh.resolution\?"):
        MeshSettings.from_config({"resolutoin": 64})


def test_a_checkpoint_naming_the_planar_classes_where_they_were_reads_them_where_they_are():
    import hydra

    from deepcurrents.checkpoint import MOVED_TARGETS, upgraded_config

    old = {"data": {"_target_": "deepcurrents.planar.PlanarPairData", "points_per_step": 8},
           "objective": {"_target_": "deepcurrents.planar.PlanarCurrentObjective",
                         "metric": {"_target_": "deepcurrents.planar.SemicircleMetric", "radius": 0.4}},
           "model": {"_target_": "deepcurrents.models.field.build_field"}, "list": [{"_target_": "x"}]}
    new = upgraded_config(old)
    assert new["data"]["_target_"] == "deepcurrents.data.planar.PlanarPairData" and new["data"]["points_per_step"] == 8
    assert new["objective"]["metric"]["_target_"] == "deepcurrents.riemannian_metric.SemicircleMetric"
    assert new["model"] == old["model"] and new["list"] == [{"_target_": "x"}]
    for target in MOVED_TARGETS.values():  # every new home exists
        assert hydra.utils.get_object(target) is not None


def test_a_planar_checkpoint_written_before_the_move_evaluates_to_its_own_metrics(tmp_path, one_thread):
    """A run's checkpoint with the old `deepcurrents.planar.*` targets (as every planar run before the move wrote
    them) passes the checkpoint check, rebuilds and evaluates to exactly the metrics its run wrote."""
    import importlib.util
    import json
    from pathlib import Path

    from conftest import compose_config

    from deepcurrents.checkpoint import MOVED_TARGETS
    from deepcurrents.training import train

    train(compose_config(["exp=planar_semicircle", "debug=tiny"], tmp_path / "run"))
    ckpt_path = tmp_path / "run" / "checkpoints" / "last.ckpt"
    ckpt = torch.load(ckpt_path, weights_only=True)
    old_of = {new: old for old, new in MOVED_TARGETS.items()}

    def downgrade(node):
        if isinstance(node, dict):
            return {k: old_of.get(v, v) if k == "_target_" else downgrade(v) for k, v in node.items()}
        return [downgrade(v) for v in node] if isinstance(node, list) else node

    ckpt["config"] = downgrade(ckpt["config"])
    assert ckpt["config"]["data"]["_target_"] == "deepcurrents.planar.PlanarPairData"
    torch.save(ckpt, tmp_path / "old.ckpt")
    repo = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("evaluate_script", repo / "src" / "evaluate.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    metrics = script.evaluate([f"ckpt={tmp_path / 'old.ckpt'}", f"out={tmp_path / 'ev'}"])
    assert metrics == json.loads((tmp_path / "run" / "surface" / "metrics.json").read_text())
