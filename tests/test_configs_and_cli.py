"""Every experiment config composes and builds; the entry script reports bad input clearly."""

import subprocess
import sys
from pathlib import Path

import pytest
import torch

from deepcurrents.config.experiments import experiment_names
from deepcurrents.geometry.curves import save_polyline_txt, trefoil
from deepcurrents.training import build, train

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = experiment_names(ROOT / "conf")
MINIMAL_EXPERIMENTS = [e for e in EXPERIMENTS if e.startswith("minimal_") or e == "disk"]
TINY = ["model=tiny", "trainer.max_steps=3", "data.points_per_step=256", "mesh.resolution=24",
        "mesh.mass_samples=1024"]


def test_the_published_minimal_experiments_exist():
    assert {"minimal_trefoil", "minimal_hopf", "minimal_borromean"} <= set(EXPERIMENTS)


@pytest.mark.parametrize("exp", ["minimal_trefoil", "minimal_hopf", "minimal_borromean"])
def test_minimal_experiments_follow_the_paper(make_config, exp):
    cfg = make_config([f"exp={exp}"])
    assert cfg.trainer.max_steps == 100_000
    assert cfg.optimizer.lr == 5e-4 and cfg.scheduler.step_size == 10_000 and cfg.scheduler.gamma == 0.6
    assert cfg.data.points_per_step == 4096 and list(cfg.data.domain) == [-1.0, 1.0]
    datamodule, module, _ = build(cfg)
    n_loops = {"minimal_trefoil": 1, "minimal_hopf": 2, "minimal_borromean": 3}[exp]
    assert len(datamodule.boundary) == n_loops and all(len(lp) == 100 for lp in datamodule.boundary.loops)
    # The paper's network: 725,249 weights counting the 3×1024 RFF matrix (§5.1).
    n = sum(p.numel() for p in module.parameters()) + sum(b.numel() for b in module.buffers())
    assert n == 725_249


@pytest.mark.parametrize("exp", MINIMAL_EXPERIMENTS)
def test_every_minimal_experiment_runs_a_few_steps(make_config, tmp_path, exp):
    cfg = make_config([f"exp={exp}", *TINY])
    metrics = train(cfg)
    assert (tmp_path / "surface" / "surface.png").is_file() and metrics["mesh_faces"] > 0
    ckpt = torch.load(tmp_path / "checkpoints" / "last.ckpt", weights_only=True)
    assert ckpt["config"]["boundary"]["name"] == cfg.boundary.name  # the full config is in the checkpoint
    assert ckpt["global_step"] == 3


def _run(*args):
    return subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), *args], check=False, capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


def test_unknown_experiment_lists_the_available_ones():
    r = _run("exp=does_not_exist")
    assert r.returncode != 0
    assert "Could not find 'exp/does_not_exist'" in r.stderr and "minimal_trefoil" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("case", ["open", "nan", "unknown-name"])
def test_bad_boundary_input_is_one_clear_line(tmp_path, case):
    if case == "unknown-name":
        args = ["boundary.name=trefoyl"]
        expect = "unknown boundary 'trefoyl'"
    else:
        p = tmp_path / "loop.txt"
        rows = ["0 0 0", "1 0 0", "1 1 0"] + (["nan 1 0", "0 0 0"] if case == "nan" else [])
        p.write_text("\n".join(rows) + "\n")
        args = ["boundary=file", f"boundary.path={p}"]
        expect = "not closed" if case == "open" else "NaN"
    r = _run(*args, "logger=none", f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2, r.stderr
    assert "error:" in r.stderr and expect in r.stderr and "Traceback" not in r.stderr


def test_a_polyline_file_trains_like_the_named_curve(make_config, tmp_path):
    p = tmp_path / "trefoil.txt"
    save_polyline_txt(trefoil(), p)
    from_file = build(make_config(["boundary=file", f"boundary.path={p}", *TINY]))[0]
    named = build(make_config(["boundary=trefoil", *TINY]))[0]
    assert torch.allclose(from_file.boundary.segments(), named.boundary.segments(), atol=1e-7)


@pytest.mark.long
def test_default_wandb_logger_runs_offline(tmp_path):
    r = _run(*TINY, "logger=wandb", f"hydra.run.dir={tmp_path}", "trainer.enable_progress_bar=false")
    assert r.returncode == 0, r.stderr[-3000:]
    runs = list((tmp_path / "wandb").glob("offline-run-*"))
    assert runs, "no offline wandb run folder"
    # The surface render and the mesh went in as media (images and a 3-D object), not only the scalars.
    media = runs[0] / "files" / "media"
    assert list(media.rglob("*.png")), sorted(p.name for p in runs[0].rglob("*"))
    assert list(media.rglob("*.glb")), sorted(p.name for p in runs[0].rglob("*"))


@pytest.mark.long
def test_a_failing_job_in_a_multirun_leaves_the_other_jobs_and_their_results(tmp_path):
    r = _run("-m", "boundary.name=trefoyl,circle", *TINY, "logger=none", "trainer.enable_progress_bar=false",
             f"hydra.sweep.dir={tmp_path}")
    assert r.returncode != 0  # the sweep reports the failure...
    assert "unknown boundary 'trefoyl'" in (tmp_path / "0" / "error.txt").read_text()
    assert (tmp_path / "1" / "metrics.json").is_file()  # ...after the other job ran to the end
    assert (tmp_path / "1" / "surface" / "surface.png").is_file()


def test_the_progress_bar_counts_steps_and_is_dropped_when_bars_are_off(tmp_path, capsys):
    from conftest import compose_config

    from deepcurrents.callbacks import StepProgressBar
    from deepcurrents.training import build, train

    cfg = compose_config(["model=tiny", "trainer.max_steps=3", "data.points_per_step=64", "mesh.resolution=16",
                          "mesh.mass_samples=512", "trainer.enable_progress_bar=true"], tmp_path / "bar")
    _, _, trainer = build(cfg)
    assert isinstance(trainer.progress_bar_callback, StepProgressBar)
    train(cfg)
    captured = capsys.readouterr()  # Lightning writes its tqdm bar to stdout
    assert "train steps (max 3)" in captured.out + captured.err
    cfg = compose_config(["model=tiny", "trainer.max_steps=3"], tmp_path / "nobar")  # the tests' default: off
    _, _, trainer = build(cfg)
    assert trainer.progress_bar_callback is None


def test_a_budgeted_run_counts_its_bar_in_training_seconds_with_the_step_beside(tmp_path, capsys):
    from types import SimpleNamespace

    from conftest import compose_config

    from deepcurrents.callbacks import budget_progress
    from deepcurrents.training import train

    clock = SimpleNamespace(budget=10.0, training_seconds_so_far=lambda: 1.0)
    # the clock's seconds, or the steps' share of max_steps in seconds of the budget where that is further along
    assert budget_progress(clock, SimpleNamespace(max_steps=100, global_step=50)) == 5.0
    assert budget_progress(clock, SimpleNamespace(max_steps=100, global_step=5)) == 1.0
    assert budget_progress(clock, SimpleNamespace(max_steps=-1, global_step=10**6)) == 1.0
    cfg = compose_config(["model=tiny", "trainer.max_steps=-1", "budget.train_seconds=2", "data.points_per_step=64",
                          "mesh.resolution=16", "mesh.mass_samples=0", "trainer.enable_progress_bar=true",
                          "callbacks.progress_bar.refresh_rate=1"], tmp_path / "bar")
    train(cfg)
    shown = capsys.readouterr()
    text = shown.out + shown.err
    assert "train seconds (2 s of training)" in text, text[-500:]  # no step limit: the budget alone
    last = text.replace("\r", "\n").strip().splitlines()[-1]
    assert "2.0/2 [" in last and "step=" in last, last  # the bar ends full, at the budget, naming the step


def test_a_bare_run_is_the_short_demo_and_says_how_to_run_the_papers(make_config, capsys):
    import importlib.util

    spec = importlib.util.spec_from_file_location("train_script", ROOT / "src" / "train.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.with_default_run(["exp=hands"]) == ["exp=hands"] and capsys.readouterr().err == ""
    argv = script.with_default_run([])
    assert "exp=minimal_trefoil" in capsys.readouterr().err
    cfg = make_config(argv)
    assert cfg.task_name == "disk" and cfg.trainer.max_steps == 600  # minutes, not the 10⁵-step default


def _cfg_job(*overrides):
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), *overrides, "--cfg", "job"], cwd=ROOT, check=False,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def test_exp_ablation_and_debug_are_chosen_without_a_plus_and_the_plus_form_still_works(make_config):
    from omegaconf import OmegaConf

    from deepcurrents.cli import canonical_overrides

    assert canonical_overrides(["+exp=hands", "+ablation=relu", "+debug=tiny", "+foo=1", "seed=2"]) == \
        ["exp=hands", "ablation=relu", "debug=tiny", "+foo=1", "seed=2"]
    plain = make_config(["exp=recon_hand", "ablation=relu"])
    assert OmegaConf.to_yaml(make_config(["+exp=recon_hand", "+ablation=relu"])) == OmegaConf.to_yaml(plain)
    assert plain.model.activation == "relu" and plain.trainer.max_steps == 10000
    # The entry script, through Hydra itself: the same composed job either way.
    assert _cfg_job("+exp=hands", "+ablation=no_rff") == _cfg_job("exp=hands", "ablation=no_rff")


@pytest.mark.parametrize("exp,data_key,value", [("disk", "points_per_step", 256),
                                                ("planar_segment", "points_per_step", 256),
                                                ("recon_hand", "surface_points_per_step", 256),
                                                ("hands_fast", "points_per_shape", 128)])
def test_debug_tiny_shrinks_any_application_and_is_absent_otherwise(make_config, exp, data_key, value):
    full, tiny = make_config([f"exp={exp}"]), make_config([f"exp={exp}", "debug=tiny"])
    assert tiny.trainer.max_steps == 3 and tiny.model.width == 16 and tiny.model.encoding.num_frequencies == 16
    assert tiny.data[data_key] == value != full.data[data_key]
    assert tiny.task_name == full.task_name and tiny.data._target_ == full.data._target_
    # Everything debug=tiny does not name is the experiment's own.
    assert tiny.optimizer == full.optimizer and tiny.boundary == full.boundary and tiny.seed == full.seed


@pytest.mark.parametrize("exp", ["recon_hand_fast", "minimal_fast"])
def test_debug_tiny_shrinks_a_grid_preset_without_giving_the_grid_rff_settings(make_config, exp):
    """The RFF's feature count is debug=tiny's only for the RFF encoding (conf/debug/encoding/): a grid given
    `num_frequencies` could not be built."""
    import hydra

    full, tiny = make_config([f"exp={exp}"]), make_config([f"exp={exp}", "debug=tiny"])
    assert tiny.model.width == 16 and tiny.trainer.max_steps == 3
    assert tiny.model.encoding == full.model.encoding and "num_frequencies" not in tiny.model.encoding
    hydra.utils.instantiate(tiny.model)


def test_each_shape_space_category_is_the_shared_base_with_its_category(make_config):
    from omegaconf import OmegaConf

    base = OmegaConf.to_container(make_config(["exp=shape_space"]))
    for category, loops in [("hands", 1), ("heads", 1), ("feet", 1), ("torsos", 5)]:
        composed = make_config([f"exp={category}"])
        assert composed.data.num_loops == loops  # the prepared category's own loop count
        cfg = OmegaConf.to_container(composed)
        assert cfg["task_name"] == f"shape_space_{category}" and cfg["data"]["category"] == category
        cfg["task_name"], cfg["data"]["category"] = "shape_space", "hands"
        assert cfg == base
