"""Resume, reproducibility, atomic and safe checkpoints, non-finite steps."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from deepcurrents.checkpoint import CheckpointError, load_checkpoint
from deepcurrents.systems.safety import AtomicCheckpointIO, NonFiniteTrainingError
from deepcurrents.training import build, train

ROOT = Path(__file__).resolve().parents[1]
TINY = ["model=tiny", "data.points_per_step=256", "mesh.mass_samples=0", "mesh.resolution=24",
        "callbacks.surface=null", "scheduler.step_size=5"]


def _params(ckpt_path):
    sd = torch.load(ckpt_path, weights_only=True)["state_dict"]
    return {k: v for k, v in sd.items()}


def _same(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_same_seed_same_result_and_other_seed_differs(tmp_path):
    from conftest import compose_config

    runs = []
    for i, seed in enumerate([3, 3, 4]):
        out = tmp_path / f"run{i}"
        train(compose_config([*TINY, "trainer.max_steps=8", f"seed={seed}"], out))
        runs.append(_params(out / "checkpoints" / "last.ckpt"))
    assert _same(runs[0], runs[1])
    assert not _same(runs[0], runs[2])


def test_resumed_run_equals_uninterrupted_run(tmp_path):
    from conftest import compose_config
    common = [*TINY, "callbacks.checkpoint.every_n_train_steps=6"]
    train(compose_config([*common, "trainer.max_steps=12"], tmp_path / "full"))
    train(compose_config([*common, "trainer.max_steps=6"], tmp_path / "part"))
    part = tmp_path / "part" / "checkpoints" / "last.ckpt"
    assert torch.load(part, weights_only=True)["global_step"] == 6
    train(compose_config([*common, "trainer.max_steps=12", f"ckpt_path={part}"], tmp_path / "resumed"))
    full = _params(tmp_path / "full" / "checkpoints" / "last.ckpt")
    resumed = _params(tmp_path / "resumed" / "checkpoints" / "last.ckpt")
    assert _same(full, resumed)  # exact: CPU, same samples per step, optimiser and schedule restored


def _train_cmd(out, steps, *extra):
    # 2048 points per step make a step slow enough (≈ 20 ms) to be killed mid-run.
    return [sys.executable, str(ROOT / "src" / "train.py"), *TINY, "data.points_per_step=2048",
            "scheduler.step_size=50", "logger=none", f"trainer.max_steps={steps}",
            "callbacks.checkpoint.every_n_train_steps=10", "trainer.enable_progress_bar=false",
            f"hydra.run.dir={out}", *extra]


@pytest.mark.long
def test_sigkill_mid_training_then_resume_in_the_same_folder(tmp_path):
    steps = 200
    subprocess.run(_train_cmd(tmp_path / "full", steps), check=True, capture_output=True, cwd=ROOT, timeout=600)
    run = tmp_path / "killed"
    proc = subprocess.Popen(_train_cmd(run, steps), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    last = run / "checkpoints" / "last.ckpt"
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        if last.is_file() and torch.load(last, weights_only=True)["global_step"] >= 20:
            break
        time.sleep(0.2)
    assert proc.poll() is None, "training finished before it could be killed; raise `steps`"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    killed_at = torch.load(last, weights_only=True)["global_step"]
    assert 0 < killed_at < steps
    r = subprocess.run(_train_cmd(run, steps, "resume=true"), check=False, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "resuming from" in r.stderr + r.stdout
    assert _same(_params(tmp_path / "full" / "checkpoints" / "last.ckpt"), _params(last))


def test_a_crash_while_saving_keeps_the_previous_checkpoint(tmp_path, monkeypatch):
    io = AtomicCheckpointIO()
    path = tmp_path / "last.ckpt"
    io.save_checkpoint({"state_dict": {"w": torch.ones(3)}}, path)

    def dying_save(obj, fh, *a, **k):
        fh.write(b"half a checkpoint")
        raise KeyboardInterrupt("killed while saving")

    monkeypatch.setattr(torch, "save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        io.save_checkpoint({"state_dict": {"w": torch.zeros(3)}}, path)
    monkeypatch.undo()
    assert torch.equal(torch.load(path, weights_only=True)["state_dict"]["w"], torch.ones(3))


class _Evil:
    def __reduce__(self):
        return (os.system, ("echo pwned",))


def test_checkpoints_load_safely(tmp_path):
    p = tmp_path / "evil.ckpt"
    torch.save({"state_dict": {}, "config": {"x": 1}, "payload": _Evil()}, p)
    with pytest.raises(CheckpointError, match="not a loadable checkpoint"):
        load_checkpoint(p)
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "missing.ckpt")


class _NaNEvery:
    """Wrap an objective so that some steps return a NaN loss."""

    def __init__(self, objective, bad_steps):
        self.objective, self.bad_steps, self.calls = objective, bad_steps, 0

    def __call__(self, field, batch):
        terms = self.objective(field, batch)
        self.calls += 1
        if self.bad_steps is None or self.calls in self.bad_steps:
            terms = {k: v * float("nan") for k, v in terms.items()}
        return terms


def test_nonfinite_steps_are_skipped_and_counted(make_config):
    dm, module, trainer = build(make_config([*TINY, "trainer.max_steps=10", "logger=csv"]))
    module.objective = _NaNEvery(module.objective, {2, 5})
    trainer.fit(module, datamodule=dm)
    assert module.guard.skipped == 2
    assert trainer.global_step == 10
    assert all(torch.isfinite(p).all() for p in module.parameters())


def test_repeated_nonfinite_steps_stop_the_run_naming_the_checkpoint(make_config):
    dm, module, trainer = build(make_config([*TINY, "trainer.max_steps=50", "logger=none"]))
    module.guard.max_consecutive = 5
    module.objective = _NaNEvery(module.objective, None)
    with pytest.raises(NonFiniteTrainingError, match="5 consecutive.*Last good checkpoint"):
        trainer.fit(module, datamodule=dm)


REPO_DATA = ROOT / "data" / "prepared"
# Tiny reconstruction and shape-space runs (the other applications' datamodules, same resume contract).
RESUME_APPS = {
    "reconstruction": ["exp=recon_hand_quick", "model=tiny", "data.category=feet", "data.points_per_step=256",
                       "data.surface_points_per_step=256", "callbacks.surface=null", "scheduler.step_size=5",
                       f"paths.root_dir={ROOT}"],
    "shape_space": ["exp=hands", "data.num_shapes=3", "data.shapes_per_batch=2", "data.points_per_shape=128",
                    "data.surface_points_per_shape=128", "data.num_workers=0", "model.encoding.num_frequencies=16",
                    "model.width=16", "model.hidden_layers=2", "model.latent_dim=8", "model.boundary_channels=8",
                    "eval.heldout_shapes=[]", "callbacks.surface=null", "scheduler.step_size=5",
                    f"paths.root_dir={ROOT}"],
}


@pytest.mark.parametrize("app", sorted(RESUME_APPS))
def test_resume_is_exact_for_the_data_driven_applications(tmp_path, app):
    """Reconstruction (closest-point metric data, surface samples) and shape spaces (augmentation by harmonic
    skinning, codes, boundary encoders) resume to the same parameters as an uninterrupted run."""
    category = "feet" if app == "reconstruction" else "hands"
    if not (REPO_DATA / category / "manifest.json").is_file():
        pytest.skip(f"data/prepared/{category} missing: run `python -m data_prep` (make prep)")
    from conftest import compose_config

    common = [*RESUME_APPS[app], "mesh.mass_samples=0", "callbacks.checkpoint.every_n_train_steps=4"]
    train(compose_config([*common, "trainer.max_steps=8"], tmp_path / "full"))
    train(compose_config([*common, "trainer.max_steps=4"], tmp_path / "part"))
    part = tmp_path / "part" / "checkpoints" / "last.ckpt"
    train(compose_config([*common, "trainer.max_steps=8", f"ckpt_path={part}"], tmp_path / "resumed"))
    full = _params(tmp_path / "full" / "checkpoints" / "last.ckpt")
    resumed = _params(tmp_path / "resumed" / "checkpoints" / "last.ckpt")
    assert _same(full, resumed)


def test_the_surface_loss_state_travels_with_the_checkpoint(tmp_path):
    """The hinge's screening choice depends on the last step's share of active points; a resumed run must
    start from the saved share (not from 'all active'), or it would evaluate its first step differently."""
    import functools

    from deepcurrents.models.field import build_field
    from deepcurrents.models.fourier import RandomFourierFeatures
    from deepcurrents.objectives import ReconstructionObjective
    from deepcurrents.systems.current_module import CurrentModule

    def module():
        field = build_field(RandomFourierFeatures(3, 8), 8, 1, "softplus")
        return CurrentModule(field, ReconstructionObjective(), functools.partial(torch.optim.Adam, lr=1e-3))

    saved = module()
    saved.objective.active_share = 0.07
    ckpt = {"state_dict": saved.state_dict()}
    saved.on_save_checkpoint(ckpt)
    torch.save(ckpt, tmp_path / "c.ckpt")
    resumed = module()
    assert resumed.objective.active_share == 1.0
    resumed.on_load_checkpoint(torch.load(tmp_path / "c.ckpt", weights_only=True))
    assert resumed.objective.active_share == 0.07


def test_a_training_step_that_cannot_fit_fails_before_training_with_the_estimate(tmp_path):
    """10⁸ points per step of the paper network would need ~1 TB: refused at build time with the numbers."""
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), "data.points_per_step=100000000",
                        "logger=none", f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, cwd=ROOT,
                       timeout=300, check=False)
    assert r.returncode == 2, r.stderr[-2000:]
    assert "a training step on 100000000 points" in r.stderr and "GiB" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "checkpoints").exists()
