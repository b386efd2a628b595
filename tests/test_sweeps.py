"""Every sweep in sweeps/ runs end to end at a tiny size (two jobs, a few steps) and its results table is written;
the SLURM launcher's code path runs locally through submitit; a failed job does not lose the others."""

import csv
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
# Every run of these tests: no wandb, CPU, tiny meshing and evaluation, one thread per job.
QUIET = ["logger=none", "trainer.accelerator=cpu", "trainer.enable_progress_bar=false", "mesh.resolution=24",
         "mesh.mass_samples=1024", "num_threads=1"]
RECON_TINY = ["debug=tiny", f"paths.root_dir={ROOT}"]
SHAPE_TINY = ["debug=tiny", "trainer.max_steps=2", f"paths.root_dir={ROOT}"]
MINIMAL_TINY = ["debug=tiny"]


def _prepared_or_skip(category):
    if not (ROOT / "data" / "prepared" / category / "manifest.json").is_file():
        pytest.skip(f"data/prepared/{category} missing: run `python -m data_prep` (make prep)")


def _script(name, *args, timeout=600):
    return subprocess.run([sys.executable, str(ROOT / "src" / name), *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=timeout, check=False)


def _sweep(config_name, *overrides):
    return _script("train.py", "-m", "--config-dir", str(ROOT / "sweeps"), "--config-name", config_name, *QUIET,
                   *overrides)


def _rows(csv_path):
    with open(csv_path) as fh:
        return list(csv.DictReader(fh))


@pytest.mark.long
def test_optuna_search_runs_two_trials_and_reports_the_best(tmp_path):
    _prepared_or_skip("hands")
    r = _sweep("optuna_recon", *RECON_TINY, "hydra.sweeper.n_trials=2", "hydra.sweeper.sampler.n_startup_trials=2",
               "model.encoding.num_frequencies=16,32", "model.width=16,32", "model.hidden_layers=2",
               f"hydra.sweep.dir={tmp_path}")
    assert r.returncode == 0, r.stderr[-4000:]
    best = yaml.safe_load((tmp_path / "optimization_results.yaml").read_text())
    assert set(best["best_params"]) >= {"model.encoding.sigma", "optimizer.lr"}
    values = []
    for job in ("0", "1"):
        overrides = (tmp_path / job / ".hydra" / "overrides.yaml").read_text()
        assert "model.encoding.sigma=" in overrides and "optimizer.lr=" in overrides
        values.append(yaml.safe_load((tmp_path / job / "metrics.json").read_text())["chamfer_symmetric"])
    assert best["best_value"] == pytest.approx(min(values))  # the reported best is the best trial's metric
    c = _script("collect_results.py", str(tmp_path), "--metrics", "chamfer_symmetric",
                "--plot", "chamfer_symmetric", "--x", "model.encoding.sigma")
    assert c.returncode == 0, c.stderr
    rows = _rows(tmp_path / "results.csv")
    assert [row["status"] for row in rows] == ["ok", "ok"]
    assert sorted(float(row["chamfer_symmetric"]) for row in rows) == pytest.approx(sorted(values))
    assert "model.encoding.sigma" in (tmp_path / "results.md").read_text()
    assert (tmp_path / "results_chamfer_symmetric_vs_model.encoding.sigma.png").stat().st_size > 5000


@pytest.mark.long
def test_recon_ablation_sweep_runs_and_tabulates(tmp_path):
    _prepared_or_skip("hands")
    r = _sweep("ablation_recon", *RECON_TINY, "ablation=full,relu", f"hydra.sweep.dir={tmp_path}")
    assert r.returncode == 0, r.stderr[-4000:]
    t = _script("ablation_table.py", str(tmp_path))
    assert t.returncode == 0, t.stderr
    table = (tmp_path / "ablation.md").read_text()
    assert "| ablation=relu |" in table and table.count("| ok |") == 2


@pytest.mark.long
def test_shape_space_ablation_sweep_runs_and_tabulates(tmp_path):
    _prepared_or_skip("hands")
    r = _sweep("ablation_shape_space", *SHAPE_TINY, "ablation=full,no_rff", f"hydra.sweep.dir={tmp_path}")
    assert r.returncode == 0, r.stderr[-4000:]
    assert "IdentityEncoding" in (tmp_path / "1" / "config.yaml").read_text()  # the ablation took effect
    c = _script("collect_results.py", str(tmp_path))
    assert c.returncode == 0, c.stderr
    rows = _rows(tmp_path / "results.csv")
    assert [(row["ablation"], row["status"]) for row in rows] == [("full", "ok"), ("no_rff", "ok")]
    assert float(rows[0]["chamfer_target_to_recon"]) > 0


@pytest.mark.long
def test_fast_shape_space_ablation_sweep_runs_with_and_without_the_interpolant_term(tmp_path):
    _prepared_or_skip("hands")
    tiny = [o for o in SHAPE_TINY if not o.startswith("eval.train_shapes")]
    r = _sweep("ablation_shape_space_fast", *tiny, "eval.train_shapes=[0,1]",
               "data.interpolant_start_step=0", "eval.code_usage_pairs=[[0,1]]", "eval.sharpness_samples=256",
               "data.near_surface_fraction=0", "budget.train_seconds=null", "model.precision=fp32",
               f"hydra.sweep.dir={tmp_path}")
    assert r.returncode == 0, r.stderr[-4000:]
    saved = [yaml.safe_load((tmp_path / str(j) / "config.yaml").read_text()) for j in (0, 1)]
    assert saved[0]["data"]["interpolant_points"] > 0 and saved[1]["data"]["interpolant_points"] == 0
    c = _script("collect_results.py", str(tmp_path))
    assert c.returncode == 0, c.stderr
    rows = _rows(tmp_path / "results.csv")
    assert [(row["ablation"], row["status"]) for row in rows] == [("full", "ok"), ("no_interpolant_mass", "ok")]
    assert all(0 < float(row["code_usage"]) < 10 for row in rows)


@pytest.mark.long
def test_submitit_launcher_runs_jobs_in_processes_and_keeps_results_of_a_failed_sweep(tmp_path):
    """hydra/launcher=slurm and this local launcher share submitit's code path; one job fails on purpose."""
    r = _script("train.py", "-m", "hydra/launcher=local_processes", "boundary.name=trefoyl,circle", *MINIMAL_TINY,
                *QUIET, f"hydra.sweep.dir={tmp_path}")
    assert r.returncode != 0  # the failure is reported...
    assert "unknown boundary 'trefoyl'" in (tmp_path / "0" / "error.txt").read_text()
    assert (tmp_path / "1" / "metrics.json").is_file() and (tmp_path / "1" / "surface" / "surface.png").is_file()
    assert list((tmp_path / ".submitit").iterdir())  # ...and the jobs ran through submitit
    c = _script("collect_results.py", str(tmp_path))
    assert c.returncode == 0, c.stderr
    rows = _rows(tmp_path / "results.csv")
    assert [row["status"] for row in rows] == ["failed", "ok"]
    assert "unknown boundary" in rows[0]["error"]


def test_slurm_launcher_config_composes_with_the_cluster_settings():
    r = _script("train.py", "hydra/launcher=slurm", "--cfg", "hydra", "--package", "hydra.launcher")
    assert r.returncode == 0, r.stderr
    launcher = yaml.safe_load(r.stdout)
    launcher = launcher.get("hydra", {}).get("launcher", launcher)
    assert launcher["_target_"].endswith("SlurmLauncher")
    assert launcher["gpus_per_node"] == 1 and launcher["max_num_timeout"] > 0


def test_the_stitched_body_seams_sweep_gives_each_part_its_step_count():
    """sweeps/stitch_body_seams.yaml: 2000 steps for the torso, arms, forearms and shins, 600 for the other parts,
    steps (not seconds) ending every job, over the same 14 parts as sweeps/stitch_body.yaml."""
    from hydra import compose, initialize_config_dir

    from deepcurrents.stitching.seams import BODY_PARTS

    long_parts = {"torsos", "arms_R", "arms_L", "forearms_R", "forearms_L", "shins_R", "shins_L"}
    sweep = yaml.safe_load((ROOT / "sweeps" / "stitch_body_seams.yaml").read_text())
    parts = sweep["hydra"]["sweeper"]["params"]["data.category"].split(",")
    assert sorted(parts) == sorted(BODY_PARTS)
    with initialize_config_dir(config_dir=str(ROOT / "sweeps"), version_base=None):
        for part in parts:
            cfg = compose(config_name="stitch_body_seams",
                          overrides=[f"data.category={part}", f"hydra.searchpath=[file://{ROOT / 'conf'}]"])
            assert cfg.trainer.max_steps == (2000 if part in long_parts else 600), part
            assert cfg.budget.train_seconds > 3600 and cfg.task_name == "stitch_body_seams"
