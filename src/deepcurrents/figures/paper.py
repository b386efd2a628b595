"""The paper's figures from the project's own runs: which runs each figure needs, and how it is drawn.

`src/figures.py` trains the runs a figure needs (each in its own folder, skipped once it has finished,
resumed if it was killed), then draws the figure into one PNG. Presets:
- `cpu`: shortened schedules (0.2–3 % of the published steps) and smaller evaluation that fit a 2-core
  machine (about two hours for all, measured); coarse, illustrations of the pipeline rather than the paper's quality;
- `paper`: the published experiments unchanged (GPU; hours to days);
- `tiny`: a few steps of tiny networks, a smoke test of the pipeline (the tests use it).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from omegaconf import OmegaConf

from deepcurrents.checkpoint import load_field
from deepcurrents.data.reconstruction import load_target
from deepcurrents.errors import ConfigError
from deepcurrents.evaluation.planar_panels import figure1
from deepcurrents.figures.volume import render_view, sample_current_grid
from deepcurrents.geometry.biot_savart import biot_savart
from deepcurrents.geometry.curves import Boundary
from deepcurrents.render import draw_surface, save_figure

MINIMAL_CURVES = ("trefoil", "hopf", "borromean")
ABLATIONS = ("full", "no_rff", "no_surface_loss", "no_boundary_weighting", "relu")
PRESETS = ("cpu", "paper", "tiny")
# The `tiny` preset: the `cpu` runs with debug=tiny (conf/debug/tiny.yaml: 3 steps of a 16-wide network), a smoke
# test of every figure's whole pipeline (train, evaluate, draw) for the tests; the pictures mean nothing.
TINY = ["debug=tiny"]
# Figure 5 interpolates between training hands 0 and 3 (two distinct poses of hands_cpu's 8).
FIG5_SHAPES = (0, 3)
# ... so its tiny run keeps 4 training hands (debug=tiny's shape spaces have 3).
TINY_EXTRA = {"fig5": [f"data.num_shapes={max(FIG5_SHAPES) + 1}"]}
# Grid of the volume renders of Figure 3 per preset (cells per axis over U).
FIG3_VOLUME_RESOLUTION = {"cpu": 80, "paper": 128, "tiny": 24}
# Interpolation grid of Figure 5 per preset: (steps per axis, marching-cubes resolution).
FIG5_GRID = {"cpu": (4, 64), "paper": (5, 128), "tiny": (2, 24)}


def figure_runs(figure: str, preset: str = "cpu") -> dict[str, list[str]]:
    """{run name: train.py overrides} of the runs a figure needs."""
    if preset not in PRESETS:
        raise ConfigError(f"unknown preset {preset!r}; known: {', '.join(PRESETS)}")
    runs = _figure_runs(figure, "cpu" if preset == "tiny" else preset)
    if preset == "tiny":
        if figure == "fig6":
            runs = dict(list(runs.items())[:2])
        runs = {name: [*ov, *TINY, *TINY_EXTRA.get(figure, [])] for name, ov in runs.items()}
    return runs


def _figure_runs(figure: str, preset: str) -> dict[str, list[str]]:
    """The `cpu` runs are named experiments (conf/exp/fig*_cpu*.yaml); `paper` runs the published ones."""
    cpu = preset == "cpu"
    if figure == "fig1":
        return {"planar_segment": ["exp=planar_segment"], "planar_semicircle": ["exp=planar_semicircle"]}
    if figure == "fig3":
        return {f"minimal_{c}": [f"exp=fig3_cpu_{c}" if cpu else f"exp=minimal_{c}"] for c in MINIMAL_CURVES}
    if figure == "fig4":
        if cpu:
            return {"recon_hand": ["exp=fig4_cpu"]}
        return {f"recon_{c}": [f"exp=recon_{c}"] for c in ("hand", "head", "foot", "torso")}
    if figure == "fig5":
        return {"shape_space_hands": ["exp=fig5_cpu" if cpu else "exp=hands"]}
    if figure == "fig6":
        return {f"ablation_{a}": ["exp=fig6_cpu" if cpu else "exp=recon_hand", f"ablation={a}"] for a in ABLATIONS}
    raise ConfigError(f"unknown figure {figure!r}; known: fig1, fig3, fig4, fig5, fig6")


def ensure_run(name: str, overrides: list[str], runs_dir: Path, repo: Path, extra: tuple[str, ...] = ()) -> Path:
    """Train one run into <runs_dir>/<name> unless it has finished (metrics.json); resumes a killed one."""
    run = runs_dir / name
    if (run / "metrics.json").is_file():
        print(f"{name}: done ({run})")
        return run
    cmd = [sys.executable, str(repo / "src" / "train.py"), *overrides, *extra, f"task_name={name}",
           f"hydra.run.dir={run}", "resume=true"]
    print(f"{name}: training -> {run}\n  {' '.join(cmd[1:])}", flush=True)
    r = subprocess.run(cmd, cwd=repo, check=False)
    if r.returncode != 0 or not (run / "metrics.json").is_file():
        raise ConfigError(f"run {name} failed (exit {r.returncode}); its log: {run / 'train.log'}")
    return run


def _load_run_field(run: Path):
    return load_field(run / "checkpoints" / "last.ckpt")


def draw_fig1(runs: dict[str, Path], path: Path) -> Path:
    return figure1({"Euclidean metric": runs["planar_segment"], "semicircle metric": runs["planar_semicircle"]},
                   path)


def draw_fig3(runs: dict[str, Path], path: Path, volume_resolution: int = 80) -> Path:
    """One row per curve: the extracted surface coloured by orientation, and the volume render of ω."""
    import trimesh

    view = (25, -60)
    fig = plt.figure(figsize=(8, 4 * len(runs)), dpi=110)
    for row, (name, run) in enumerate(runs.items()):
        field, cfg = _load_run_field(run)
        boundary = Boundary.from_config(**cfg.boundary)
        loops = [lp.numpy() for lp in boundary.loops]
        mesh = trimesh.load(run / "surface" / "mesh.ply", force="mesh")
        steps = int(cfg.trainer.max_steps)
        ax = fig.add_subplot(len(runs), 2, 2 * row + 1, projection="3d")
        draw_surface(ax, np.asarray(mesh.vertices), np.asarray(mesh.faces), loops, view, 1.0,
                     f"{name}: surface ({steps} steps)")
        seg = boundary.segments()
        omega = sample_current_grid(field, lambda x, seg=seg: biot_savart(x, seg), volume_resolution,
                                    tuple(cfg.data.domain))
        ax = fig.add_subplot(len(runs), 2, 2 * row + 2)
        ax.imshow(render_view(omega, view))
        ax.set_title(f"{name}: volume render of ω", fontsize=9)
        ax.axis("off")
    return save_figure(fig, path, "Figure 3: minimal surfaces, coloured by orientation")


def _stack_images(items: list[tuple[str, Path]], path: Path, title: str, width: float = 12) -> Path:
    items = [(label, p) for label, p in items if p.is_file()]
    if not items:
        raise ConfigError(f"no images to put into {path}")
    imgs = [plt.imread(p) for _, p in items]
    aspects = [im.shape[0] / im.shape[1] for im in imgs]
    fig, axes = plt.subplots(len(imgs), 1, figsize=(width, width * sum(aspects) + 0.4 * len(imgs)), squeeze=False,
                             dpi=90, gridspec_kw={"height_ratios": aspects})
    for ax, (label, _), im in zip(axes[:, 0], items, imgs):
        ax.imshow(im)
        ax.set_title(label, fontsize=10)
        ax.axis("off")
    return save_figure(fig, path, title)


def draw_fig4(runs: dict[str, Path], path: Path) -> Path:
    return _stack_images([(name, run / "surface" / "comparison.png") for name, run in runs.items()], path,
                         "Figure 4: targets (top rows) and reconstructions (bottom rows)")


def draw_fig5(runs: dict[str, Path], path: Path, repo: Path, preset: str = "cpu") -> Path:
    run = runs["shape_space_hands"]
    out = run / "interpolation"
    steps, resolution = FIG5_GRID[preset]
    if not (out / "grid.png").is_file():
        cmd = [sys.executable, str(repo / "src" / "interpolate.py"), f"ckpt={run / 'checkpoints' / 'last.ckpt'}",
               f"a={FIG5_SHAPES[0]}", f"b={FIG5_SHAPES[1]}", f"grid={steps}", f"resolution={resolution}", f"out={out}"]
        r = subprocess.run(cmd, cwd=repo, check=False)
        if r.returncode != 0:
            raise ConfigError(f"interpolation of {run} failed (exit {r.returncode})")
    return _stack_images([("codes (rows) × boundaries (columns)", out / "grid.png"),
                          ("boundary-only edits: one loop rescaled", out / "strip.png")], path,
                         "Figure 5: interpolation in the hand shape space")


def draw_fig6(runs: dict[str, Path], path: Path) -> Path:
    """The ablation row: the target, then each ablation's reconstruction, one oblique view each."""
    import json

    import trimesh

    view = (25, -60)
    cfg = OmegaConf.load(next(iter(runs.values())) / "config.yaml")  # every ablation has the same target
    target = load_target(cfg.data.root, cfg.data.category, int(cfg.data.index))
    tv = target.vertices.numpy()
    centre = 0.5 * (tv.min(0) + tv.max(0))
    lim = 0.55 * float((tv.max(0) - tv.min(0)).max())
    loops = [lp - centre for lp in target.loop_points()]
    panels = [("target", tv - centre, target.faces.numpy())]
    for name, run in runs.items():
        mesh = trimesh.load(run / "surface" / "mesh.ply", force="mesh")
        m = json.loads((run / "surface" / "metrics.json").read_text())
        label = f"{name.removeprefix('ablation_')}\nChamfer {m.get('chamfer_symmetric', float('nan')):.4f}"
        panels.append((label, np.asarray(mesh.vertices) - centre, np.asarray(mesh.faces)))
    fig = plt.figure(figsize=(3 * len(panels), 3.4), dpi=110)
    for i, (label, v, f) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1, projection="3d")
        draw_surface(ax, v, f, loops, view, lim, label)
    return save_figure(fig, path, "Figure 6: §5.4 ablations on one hand")


def make_figure(figure: str, out_dir: Path, runs_dir: Path, repo: Path, preset: str = "cpu",
                extra: tuple[str, ...] = ()) -> Path:
    """Train what `figure` needs (if not done; `extra` overrides go to every run) and draw <out_dir>/<figure>.png."""
    runs = {name: ensure_run(name, ov, runs_dir / preset, repo, extra)
            for name, ov in figure_runs(figure, preset).items()}
    path = out_dir / f"{figure}.png"
    draw = {"fig1": draw_fig1, "fig4": draw_fig4, "fig6": draw_fig6}
    if figure == "fig3":
        return draw_fig3(runs, path, FIG3_VOLUME_RESOLUTION[preset])
    if figure == "fig5":
        return draw_fig5(runs, path, repo, preset)
    return draw[figure](runs, path)
