"""The validation layer: config rules, boundaries inside U and near its walls, checkpoints of
another problem, wall contact of an extracted surface."""

import logging
import math
import os

import numpy as np
import pytest
import torch
import trimesh

from deepcurrents.checkpoint import CheckpointError, check_resume, load_field
from deepcurrents.errors import ConfigError, DeepCurrentsError
from deepcurrents.evaluation.minimal import wall_contact
from deepcurrents.geometry.curves import Boundary, BoundaryError, check_inside_domain, load_polyline_file
from deepcurrents.validation import validate_config


@pytest.mark.parametrize("override, message", [
    ("data.points_per_step=0", "data.points_per_step=0: must be a positive integer"),
    ("model.width=-4", "model.width=-4: must be a positive integer"),
    ("model.hidden_layers=2.5", "model.hidden_layers=2.5: must be a positive integer"),
    ("optimizer.lr=0", "optimizer.lr=0: must be a number in (0, 1000]"),
    ("optimizer.lr=nan", "optimizer.lr=nan: must be a number in (0, 1000]"),
    ("optimizer.lr=1e38", "optimizer.lr=1e+38: must be a number in (0, 1000]"),  # Adam's first step: not in fp32
    ("mesh.resolution=abc", "mesh.resolution='abc': must be an integer >= 8"),
    ("mesh.resolution=1", "mesh.resolution=1: must be an integer >= 8"),
    ("mesh.mass_samples=1000000000", ("mesh.mass_samples=1000000000: must be an integer in [0, 16777216] (0 skips the "
     "mass estimate)")),
    ("boundary.radius=abc", "boundary.radius='abc': must be a positive finite number"),
    ("boundary.n=2", "boundary.n=2: must be an integer >= 3 (vertices per loop)"),
    ("mesh.prune_delta=-1e-3", "mesh.prune_delta=-0.001: must be a non-negative finite number"),
    ("mesh.level=middle", "mesh.level='middle': must be one of boundary, surface"),
    ("mesh.prune_relative=1.0", "mesh.prune_relative=1.0: must be a number in [0, 1) (0: the paper's absolute δ alone)"),
    ("mesh.prune_relative=abc", ("mesh.prune_relative='abc': must be a number in [0, 1) (0: the paper's absolute δ "
     "alone)")),
    ("mesh.prune_relative=0.5", ("mesh.prune_relative=0.5: must be 0 here: the relative threshold is read by the "
     "reconstruction evaluator only")),
    ("mesh.level=surface", ("mesh.level='surface': must be boundary for a minimal surface (surface averages f over a "
     "target mesh, and this run has none)")),
    ("data.domain=[1,-1]", "data.domain=[1, -1]: must be [lo, hi] with lo < hi"),
    ("num_threads=0", (f"num_threads=0: must be a positive integer up to this machine's {os.cpu_count()} cores, or "
     "null (torch's default)")),
    ("model.encoding.sigma=null", "model.encoding.sigma=None: must be a positive finite number"),
    ("scheduler.gamma=1.5", "scheduler.gamma=1.5: must be a number in [0, 1]"),
    ("model.encoding.sigma=-2", "model.encoding.sigma=-2: must be a positive finite number"),
    ("seed=-1", "seed=-1: must be an integer in [0, 4294967295]"),
    ("seed=4294967296", "seed=4294967296: must be an integer in [0, 4294967295]"),
    ("+loss_weights.code_norm=-1", "loss_weights.code_norm=-1: must be a non-negative finite number"),
    ("+loss_weights.surface=abc", "loss_weights.surface='abc': must be a non-negative finite number"),
    ("model.compile=yes", "model.compile='yes': must be true or false"),
    ("model.hidden_layers=1000000000000", ("a network of 6.55e+16 parameters (model.width=256, "
     "model.hidden_layers=1000000000000, model.encoding.num_frequencies=1024) needs about")),
])
def test_each_rule_names_the_key_the_value_and_what_is_allowed(make_config, override, message):
    with pytest.raises(DeepCurrentsError) as e:
        validate_config(make_config([override]))
    assert str(e.value) == message or (message.endswith("needs about") and str(e.value).startswith(message))


def test_rules_follow_the_application(make_config):
    """Keys of other applications are skipped; each application's own are checked."""
    validate_config(make_config(["exp=recon_hand_fast"]))  # mesh.level=surface: a reconstruction has a target
    validate_config(make_config(["exp=hands_cpu"]))
    validate_config(make_config(["model=grid"]))
    validate_config(make_config(["model/encoding=identity"]))  # null RFF settings are the identity's own
    with pytest.raises(ConfigError, match=r"^data.near_surface_fraction=1.0: must be a number in \[0, 1\)"):
        validate_config(make_config(["exp=recon_hand_fast", "data.near_surface_fraction=1.0"]))
    with pytest.raises(ConfigError, match=r"^data.near_boundary_fraction=-0.5: must be a number in \[0, 1\)"):
        validate_config(make_config(["data.near_boundary_fraction=-0.5"]))
    with pytest.raises(ConfigError, match=r"^data.near_boundary_radius=0: must be a positive finite number$"):
        validate_config(make_config(["data.near_boundary_fraction=0.3", "data.near_boundary_radius=0"]))
    with pytest.raises(ConfigError, match="^model.frame='world': must be one of none, loops$"):
        validate_config(make_config(["exp=hands_cpu", "model.frame=world"]))
    validate_config(make_config(["exp=hands_fast", "eval.fit_init=best_training"]))
    with pytest.raises(ConfigError, match="^eval.fit_init='zero': must be one of mean, best_training$"):
        validate_config(make_config(["exp=hands_fast", "eval.fit_init=zero"]))
    validate_config(make_config(["exp=hands_fast", "objective.code_penalty=true", "+loss_weights.code_norm=0"]))
    with pytest.raises(ConfigError, match="^objective.code_penalty='yes': must be true or false$"):
        validate_config(make_config(["exp=hands_fast", "objective.code_penalty=yes"]))
    with pytest.raises(ConfigError, match="^data.shapes_per_batch=0"):
        validate_config(make_config(["exp=hands_cpu", "data.shapes_per_batch=0"]))
    with pytest.raises(ConfigError, match="^model.encoding.levels=0"):
        validate_config(make_config(["model=grid", "model.encoding.levels=0"]))


def test_the_evaluation_settings_are_the_applications_own_typed_eval_group(make_config):
    """`eval:` holds the chosen application's evaluation settings (config.evaluation), composed from its data option
    with each default written once; an unknown key is refused with the nearest one; a run without settings (a
    minimal surface) has no `eval:` and refuses one."""
    from omegaconf import OmegaConf

    from deepcurrents.config.evaluation import ReconstructionEval, ShapeSpaceEval
    from deepcurrents.config.settings import defaults

    ss, recon, minimal = (make_config([o]) for o in ("exp=hands", "exp=recon_hand", "exp=minimal_trefoil"))
    assert OmegaConf.to_container(recon.eval) == defaults(ReconstructionEval)
    assert ShapeSpaceEval.from_config(ss.eval) == ShapeSpaceEval(heldout_shapes=(96, 97, 98, 99), fit_steps=500)
    assert set(ss.eval) == set(defaults(ShapeSpaceEval))  # exp=hands (the paper's) fits four held-out hands
    assert "eval" not in minimal and not any(k in ss.data for k in ("eval_samples", "heldout_shapes", "fit_steps"))
    for override, message in [
        ("eval.samples=0", "^eval.samples=0: must be a positive integer$"),
        ("eval.fscore_tau=-1", "^eval.fscore_tau=-1: must be a positive finite number$"),
        ("eval.heldout_shapes=[-1]", "^eval.heldout_shapes=\\[-1\\]: must be all or a list of mesh indices"),
        ("+eval.sample=5", "^eval.sample: unknown setting; did you mean eval.samples\\?"),
    ]:
        with pytest.raises(ConfigError, match=message):
            validate_config(make_config(["exp=hands", override]))
    with pytest.raises(ConfigError, match="^eval.samples: a minimal surface run has no eval: settings$"):
        validate_config(make_config(["exp=minimal_trefoil", "+eval.samples=5"]))


def test_a_config_saved_with_the_evaluation_under_data_is_read_with_it_under_eval():
    from deepcurrents.checkpoint import upgraded_config
    from deepcurrents.config.evaluation import MOVED_KEYS

    old = {"data": {"_target_": "deepcurrents.data.shape_space.ShapeSpaceData", "num_shapes": 8,
                    "eval_samples": 20000, "eval_shapes": "all", "heldout_shapes": [8], "fit_steps": None,
                    "fit_init": "best_training", "code_usage_pairs": [[0, 3]]}, "seed": 1}
    new = upgraded_config(old)
    assert new["data"] == {"_target_": "deepcurrents.data.shape_space.ShapeSpaceData", "num_shapes": 8}
    assert new["eval"] == {"samples": 20000, "train_shapes": "all", "heldout_shapes": [8],
                           "fit_init": "best_training", "code_usage_pairs": [[0, 3]]}  # a null fit_steps: default
    assert new["seed"] == 1 and upgraded_config(new) == new
    assert all(k.startswith("data.") and v.startswith("eval.") for k, v in MOVED_KEYS.items())


def _saddle_square(reach=0.8, n=50):
    """A square loop of half-width `reach` in xy, lifted by the saddle z = 0.4 xy / reach²."""
    corners = [(reach, reach), (-reach, reach), (-reach, -reach), (reach, -reach)]
    pts = []
    for k in range(4):
        a, b = np.array(corners[k]), np.array(corners[(k + 1) % 4])
        for t in np.linspace(0, 1, n, endpoint=False):
            x, y = a + (b - a) * t
            pts.append((x, y, 0.4 * x * y / reach**2))
    return Boundary([torch.tensor(pts, dtype=torch.float64)])


def test_a_loop_outside_the_domain_is_refused_and_one_near_a_wall_warned(caplog):
    with pytest.raises(BoundaryError, match=r"outside data.domain=\[-1, 1\]"):
        check_inside_domain(Boundary.from_config("circle", radius=5.0), (-1.0, 1.0))
    with caplog.at_level(logging.WARNING):
        assert check_inside_domain(_saddle_square(0.8), (-1.0, 1.0)) == pytest.approx(0.2)
    assert "comes within 0.200 of the domain's wall" in caplog.text  # its wall band (1.43) < its vector area (2.56)
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        for name in ("circle", "trefoil", "hopf", "borromean"):  # the paper's curves: no warning
            check_inside_domain(Boundary.from_config(name), (-1.0, 1.0))
        check_inside_domain(_saddle_square(0.8), (-2.0, 2.0))  # the same loop in a wider U
    assert caplog.text == ""


def test_a_huge_coordinate_is_named_as_such_not_as_a_repeated_vertex(tmp_path):
    t = np.linspace(0, 2 * np.pi, 41)
    loop = np.stack([0.5 * np.cos(t), 0.5 * np.sin(t), 0 * t], 1)
    loop[3, 0] = 1e30
    p = tmp_path / "loop.txt"
    np.savetxt(p, loop)
    with pytest.raises(BoundaryError, match=r"vertex 3 lies at \[1e\+30.*far outside the domain"):
        load_polyline_file(p)
    (tmp_path / "bytes.txt").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(BoundaryError, match="not a text file of x y z rows"):
        load_polyline_file(tmp_path / "bytes.txt")


def _grid_sheet(half, n):
    """A flat square sheet z = 0, |x|, |y| <= half, triangulated on an n × n grid."""
    xs = np.linspace(-half, half, n)
    v = np.array([(x, y, 0.0) for y in xs for x in xs])
    f = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i
            f += [(a, b, c), (a, c, d)]
    return trimesh.Trimesh(v, np.array(f), process=False)


def test_wall_contact_of_an_extracted_surface():
    inside = wall_contact(_grid_sheet(0.5, 9), (-1.0, 1.0), 128)
    assert inside == {"reaches_domain_wall": 0.0, "border_on_walls_fraction": 0.0}
    # a sheet cut by the walls x = ±1 only: two of its four border sides lie on walls
    v = _grid_sheet(1.0, 9).vertices * np.array([1.0, 0.5, 1.0])
    half = wall_contact(trimesh.Trimesh(v, _grid_sheet(1.0, 9).faces, process=False), (-1.0, 1.0), 128)
    assert half["reaches_domain_wall"] == 1.0
    assert half["border_on_walls_fraction"] == pytest.approx(2 * 1.0 / (2 * 1.0 + 2 * 2.0))
    assert wall_contact(_grid_sheet(1.0, 9), (-1.0, 1.0), 128)["border_on_walls_fraction"] == pytest.approx(1.0)


def _tiny_checkpoint(tmp_path, make_config, extra=()):
    from deepcurrents.training import train

    cfg = make_config(["model=tiny", "trainer.max_steps=2", "data.points_per_step=64", "mesh.resolution=16",
                       "mesh.mass_samples=0", *extra])
    train(cfg)
    return tmp_path / "checkpoints" / "last.ckpt", cfg


def test_a_resume_of_another_problem_is_refused_unless_forced(tmp_path, make_config, caplog):
    from omegaconf import OmegaConf

    ckpt, cfg = _tiny_checkpoint(tmp_path, make_config)
    same = OmegaConf.to_container(cfg, resolve=True)
    check_resume(ckpt, same)  # the run's own config: accepted
    other = make_config(["model=tiny", "boundary=trefoil"])
    with pytest.raises(CheckpointError, match="was trained with boundary.name=circle, this run has boundary.name=trefoil"):
        check_resume(ckpt, OmegaConf.to_container(other, resolve=True))
    wider = make_config(["model=tiny", "model.width=32"])
    with pytest.raises(CheckpointError, match="model.width=64, this run has model.width=32"):
        check_resume(ckpt, OmegaConf.to_container(wider, resolve=True))
    faster = make_config(["model=tiny", "model.precision=bf16"])  # how, not what: allowed
    check_resume(ckpt, OmegaConf.to_container(faster, resolve=True))
    with caplog.at_level(logging.WARNING):
        check_resume(ckpt, OmegaConf.to_container(other, resolve=True), anyway=True)
    assert "resume_anyway" in caplog.text


def test_a_checkpoint_naming_a_foreign_class_is_refused(tmp_path, make_config):
    ckpt, _ = _tiny_checkpoint(tmp_path, make_config)
    state = torch.load(ckpt, weights_only=True)
    state["config"]["model"]["_target_"] = "os.system"
    evil = tmp_path / "evil.ckpt"
    torch.save(state, evil)
    with pytest.raises(CheckpointError, match="names 'os.system', not a class of this project"):
        load_field(evil)
    # reached through a project module that imports os: still os.system, still refused
    state["config"]["model"]["_target_"] = "deepcurrents.utils.atomic.os.system"
    torch.save(state, evil)
    with pytest.raises(CheckpointError, match="names 'deepcurrents.utils.atomic.os.system', not a class of this"):
        load_field(evil)
    state["config"]["model"]["_target_"] = "deepcurrents.models.field.build_field"
    state["config"]["model"]["width"] = 7  # weights of another shape than the config says
    torch.save(state, evil)
    with pytest.raises(CheckpointError, match="weights do not fit the network"):
        load_field(evil)
    with torch.no_grad():
        assert math.isfinite(float(load_field(ckpt)[0](torch.zeros(2, 3)).sum()))


def test_a_warm_start_loads_the_network_only_and_refuses_what_does_not_fit(tmp_path, make_config):
    """init_from: the checkpoint's field weights, exactly, in a fresh module (another boundary is fine: a warm start
    is for another problem); a network of another shape, a missing file, or init_from with a resume: one error."""
    from deepcurrents.training import build, warm_start
    from deepcurrents.validation import validate_run_config

    ckpt, _ = _tiny_checkpoint(tmp_path, make_config)
    saved = torch.load(ckpt, weights_only=True)["state_dict"]
    _, module, _ = build(make_config(["model=tiny", "boundary=trefoil", "mesh.mass_samples=0"]))
    assert any(not torch.equal(v, saved[f"field.{k}"]) for k, v in module.field.state_dict().items())
    warm_start(module, ckpt)
    assert all(torch.equal(v, saved[f"field.{k}"]) for k, v in module.field.state_dict().items())
    _, wider, _ = build(make_config(["model=tiny", "model.width=32", "mesh.mass_samples=0"]))
    with pytest.raises(CheckpointError, match="has shape"):
        warm_start(wider, ckpt)
    with pytest.raises(ConfigError, match="init_from='nowhere.ckpt': no such checkpoint file"):
        validate_run_config(make_config(["model=tiny", "init_from=nowhere.ckpt"]))
    from deepcurrents.training import train

    with pytest.raises(ConfigError, match="either resumes"):
        train(make_config(["model=tiny", f"init_from={ckpt}", f"ckpt_path={ckpt}", "trainer.max_steps=2",
                           "data.points_per_step=64", "mesh.resolution=16", "mesh.mass_samples=0"]))


@pytest.mark.parametrize("option", ["minimal", "reconstruction", "body_part", "shape_space", "planar"])
def test_each_data_default_is_written_once_in_its_settings_class(make_config, option):
    """conf/data/<option>.yaml holds its `_target_` and the run's interpolations only; every other key and value
    composed into `data:` is its settings class's (config.data), and the datamodule's keyword defaults are the same."""
    import inspect

    import hydra
    from omegaconf import OmegaConf

    from deepcurrents.config.data import DATA_SETTINGS, INTERPOLATED_KEYS, SETTINGS_OF_TARGET
    from deepcurrents.config.settings import defaults

    cfg = make_config([f"data={option}"])
    data = OmegaConf.to_container(cfg.data, resolve=False)
    target = data.pop("_target_")
    settings = DATA_SETTINGS[option]
    assert SETTINGS_OF_TARGET[target] is settings
    own = {k: v for k, v in data.items() if k not in INTERPOLATED_KEYS and not OmegaConf.is_interpolation(cfg.data, k)}
    expected = {k: list(v) if isinstance(v, tuple) else v for k, v in defaults(settings).items()
                if not (k in cfg.data and OmegaConf.is_interpolation(cfg.data, k))}  # body_part: index is ${.body}
    assert own == expected
    params = inspect.signature(hydra.utils.get_class(target)).parameters
    for key, value in defaults(settings).items():
        if key in expected and key in params and params[key].default is not inspect.Parameter.empty:
            assert params[key].default == value, (option, key)


@pytest.mark.parametrize("option", ["reconstruction", "shape_space"])
def test_each_objective_default_is_written_once_in_its_settings_class(make_config, option):
    """conf/objective/<option>.yaml is its `_target_` over config.objective's defaults, which the objective's
    keyword defaults are too; a bad value is refused by that class's rule."""
    import inspect

    import hydra
    from omegaconf import OmegaConf

    from deepcurrents.config.objective import OBJECTIVE_SETTINGS, SETTINGS_OF_TARGET
    from deepcurrents.config.settings import defaults

    cfg = make_config([f"data={option}", f"objective={option}"])
    node = OmegaConf.to_container(cfg.objective)
    target = node.pop("_target_")
    assert SETTINGS_OF_TARGET[target] is OBJECTIVE_SETTINGS[option] and node == defaults(OBJECTIVE_SETTINGS[option])
    params = inspect.signature(hydra.utils.get_class(target)).parameters
    assert all(params[k].default == v for k, v in node.items())
    with pytest.raises(ConfigError, match="^objective.margin=0: must be a positive finite number$"):
        validate_config(make_config([f"data={option}", f"objective={option}", "objective.margin=0"]))
