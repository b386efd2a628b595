"""The volume renderer on a current with a known picture, the results collector on every kind of run folder, and
the figure command's errors."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from deepcurrents.errors import ConfigError
from deepcurrents.figures.volume import render_view, sample_current_grid
from deepcurrents.results import collect, plot_metric, write_tables

ROOT = Path(__file__).resolve().parents[1]


def sheet_current(resolution=48, half=0.5, normal=(0.0, 0.0, 1.0)):
    """ω = n on the cells of the square |x|, |y| ≤ half at z ≈ 0 (one cell thick), zero elsewhere: (R, R, R, 3)."""
    c = -1 + (torch.arange(resolution) + 0.5) * 2 / resolution
    zz, yy, xx = torch.meshgrid(c, c, c, indexing="ij")
    on = (xx.abs() <= half) & (yy.abs() <= half) & (zz.abs() < 1.0 / resolution + 1e-6)
    return on[..., None] * torch.tensor(normal)


def test_a_flat_sheet_renders_as_a_square_in_its_normal_colour_from_above_and_a_line_edge_on():
    omega = sheet_current()
    top = render_view(omega, view=(90, -90), image_size=128)
    covered = (top < 0.97).any(-1)
    # The image spans [-√3, √3]; the sheet [-0.5, 0.5]²: a fraction (1/(2√3))² ≈ 0.083 of the pixels.
    assert covered.mean() == pytest.approx((1 / (2 * np.sqrt(3))) ** 2, rel=0.2)
    centre = top[60:68, 60:68].reshape(-1, 3).mean(0)
    # RGB = (1 + n)/2 = (0.5, 0.5, 1) composited over white: blue stays 1, red and green drop towards 0.5.
    assert centre[2] > 0.95 and centre[0] < 0.85 and abs(centre[0] - centre[1]) < 0.02
    side = render_view(omega, view=(0, 0), image_size=128)
    rows = np.nonzero((side < 0.97).any(-1).any(1))[0]
    assert 0 < len(rows) <= 4  # seen edge-on: a line a few pixels thick
    flipped = render_view(sheet_current(normal=(0.0, 0.0, -1.0)), view=(90, -90), image_size=128)
    assert flipped[60:68, 60:68, 2].mean() < centre[2] - 0.2  # orientation shows as colour


def square(y: float, half: float, facing: int) -> tuple[np.ndarray, np.ndarray]:
    """The square |x|, |z| ≤ half in the plane at y, its normal ±y (`facing`): (4, 3) vertices, (2, 3) faces."""
    v = np.array([[-half, y, -half], [half, y, -half], [half, y, half], [-half, y, half]])
    f = np.array([[0, 1, 2], [0, 2, 3]]) if facing < 0 else np.array([[0, 2, 1], [0, 3, 2]])
    return v, f


def test_a_to_scale_render_frames_a_tall_box_in_a_tall_panel_and_paints_near_faces_over_far_ones(tmp_path):
    import matplotlib.pyplot as plt
    from PIL import Image

    from deepcurrents.render import draw_orthographic, projected_extent, render_comparison

    box = np.array([[x, y, z] for x in (0, 0.2) for y in (0, 0.1) for z in (0, 1.0)])
    assert projected_extent(box, (0, -90)) == pytest.approx([0.2, 1.0])  # the front: x across, z up
    assert projected_extent(box, (0, 0)) == pytest.approx([0.1, 1.0])  # the left side: y across
    # A purple square (normal −y, towards the front view's camera) before a larger green one (normal +y).
    (va, fa), (vb, fb) = square(-0.5, 0.3, -1), square(0.5, 0.6, +1)
    fig, ax = plt.subplots(figsize=(2, 2), dpi=100)
    fig.subplots_adjust(0, 0, 1, 1)
    # The far square listed last: drawn in list order it would cover the near one.
    draw_orthographic(ax, np.concatenate([va, vb]), np.concatenate([fa, fb + 4]), view=(0, -90), half=(1, 1))
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0
    plt.close(fig)
    centre, ring = image[95:105, 95:105].reshape(-1, 3).mean(0), image[100, 45:55].mean(0)
    assert centre[1] < 0.1 and centre[0] > 0.4 and centre[2] > 0.4  # RGB (1 + n)/2 = (0.5, 0, 0.5)
    assert ring[1] > 0.9 and ring[0] < 0.6  # (0.5, 1, 0.5) where only the far square is
    tall = box - box.mean(0)
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5]])
    out = render_comparison(tmp_path / "tall.png", (tall, faces), (tall, faces), views=((0, -90), (0, 0)),
                            size=3.0, to_scale=True)
    width, height = Image.open(out).size
    assert height > 1.5 * width  # panels 0.45 of their height wide (the narrowest allowed), not squares


def test_sampling_a_field_on_the_grid_gives_grad_f_plus_alpha():
    field = lambda x, c=None: (x * torch.tensor([1.0, -2.0, 0.5])).sum(-1)  # ∇f = (1, −2, 0.5)
    omega = sample_current_grid(field, lambda x: torch.zeros_like(x) + torch.tensor([0.0, 2.0, 0.0]), 8)
    assert omega.shape == (8, 8, 8, 3)
    assert torch.allclose(omega, torch.tensor([1.0, 0.0, 0.5]).expand_as(omega))


def _fake_run(folder: Path, overrides: list[str], metrics: dict | None = None, error: str | None = None):
    (folder / ".hydra").mkdir(parents=True)
    (folder / "config.yaml").write_text("task_name: x\n")
    (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    if metrics is not None:
        (folder / "metrics.json").write_text(json.dumps(metrics))
    if error is not None:
        (folder / "error.txt").write_text(error + "\n")


def test_results_table_keeps_failed_and_unfinished_runs_and_shows_what_varies(tmp_path):
    _fake_run(tmp_path / "0", ["+exp=a", "model.width=64"], {"chamfer": 0.02, "train/loss": 1.0})
    _fake_run(tmp_path / "1", ["+exp=a", "model.width=128"], {"chamfer": 0.01, "train/loss": 0.5})
    _fake_run(tmp_path / "2", ["+exp=a", "model.width=256"], error="ConfigError: bad width")
    _fake_run(tmp_path / "10", ["+exp=a", "model.width=512"])  # killed: neither metrics nor error
    rows = collect([tmp_path])
    assert [Path(r["run"]).name for r in rows] == ["0", "1", "2", "10"]  # job-number order
    assert [r["status"] for r in rows] == ["ok", "ok", "failed", "unfinished"]
    csv_path, md_path = write_tables(rows, tmp_path / "results", ["chamfer"])
    md = md_path.read_text()
    assert "model.width" in md and "exp" not in md.splitlines()[0]  # only what varies is a column
    assert "failed: ConfigError: bad width" in md and "unfinished" in md
    assert "train/loss" in csv_path.read_text().splitlines()[0]  # the CSV keeps every metric
    png = plot_metric(rows, "chamfer", "model.width", tmp_path / "p.png")
    assert png.stat().st_size > 5000
    with pytest.raises(ConfigError, match="no run reported fscore"):
        write_tables(rows, tmp_path / "r2", ["fscore"])
    with pytest.raises(ConfigError, match="no such folder"):
        collect([tmp_path / "missing"])


@pytest.mark.parametrize("args,expect", [([], "which figure"), (["fig2"], "unknown figure 'fig2'"),
                                         (["fig1", "preset=gpu"], "unknown preset 'gpu'"),
                                         (["fig1", "colour=red"], "unknown argument 'colour=red'")])
def test_figure_command_explains_bad_arguments(args, expect, tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "src" / "figures.py"), *args, f"runs={tmp_path}"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120, check=False)
    assert r.returncode == 2 and expect in r.stderr and "Traceback" not in r.stderr, r.stderr


# What each figure's tiny run leaves besides its picture (`make figures` in miniature).
FIGURE_RUN_FILES = {"fig1": ["planar_semicircle/surface/field.npz"], "fig3": ["minimal_trefoil/surface/mesh.ply"],
                    "fig4": ["recon_hand/surface/mesh.ply"], "fig5": ["shape_space_hands/interpolation/grid.png"],
                    "fig6": ["ablation_full/metrics.json", "ablation_no_rff/metrics.json"]}


@pytest.mark.long
@pytest.mark.parametrize("fig", sorted(FIGURE_RUN_FILES))
def test_every_figure_command_runs_end_to_end_at_the_tiny_preset(tmp_path, fig):
    """Each figure trains its runs (3 steps, tiny networks), evaluates and draws; one test per figure, so that the
    test workers share them (`python src/figures.py all` runs the same commands one after another)."""
    if not (ROOT / "data" / "prepared" / "hands" / "manifest.json").is_file():
        pytest.skip("data/prepared/hands missing: run `python -m data_prep` (make prep)")
    r = subprocess.run([sys.executable, str(ROOT / "src" / "figures.py"), fig, "preset=tiny", "threads=1",
                        f"out={tmp_path / 'out'}", f"runs={tmp_path / 'runs'}"], capture_output=True, text=True,
                       cwd=ROOT, timeout=900, check=False)
    assert r.returncode == 0, r.stderr[-4000:]
    assert (tmp_path / "out" / f"{fig}.png").stat().st_size > 20_000, fig
    runs = tmp_path / "runs" / "tiny"
    for rel in FIGURE_RUN_FILES[fig]:
        assert (runs / rel).is_file(), rel
    if fig == "fig6":
        assert sorted(p.name for p in runs.glob("ablation_*")) == ["ablation_full", "ablation_no_rff"]


def test_group_table_gives_mean_std_min_max_per_value_and_counts_failed_runs(tmp_path):
    from deepcurrents.results import group_summary, write_group_table

    _fake_run(tmp_path / "0", ["data.category=hands", "data.index=0"], {"chamfer": 0.01})
    _fake_run(tmp_path / "1", ["data.category=hands", "data.index=1"], {"chamfer": 0.03})
    _fake_run(tmp_path / "2", ["data.category=heads", "data.index=0"], {"chamfer": 0.02})
    _fake_run(tmp_path / "3", ["data.category=heads", "data.index=1"], error="MeshingError: empty")
    _fake_run(tmp_path / "4", ["data.category=feet", "data.index=0"])  # unfinished
    rows = collect([tmp_path])
    by = {s["data.category"]: s for s in group_summary(rows, "data.category", ["chamfer"])}
    assert list(by) == ["hands", "heads", "feet"]
    assert by["hands"]["n"] == 2 and by["hands"]["chamfer/mean"] == pytest.approx(0.02)
    assert by["hands"]["chamfer/std"] == pytest.approx(0.01 * 2 ** 0.5)  # sample std of {0.01, 0.03}
    assert (by["hands"]["chamfer/min"], by["hands"]["chamfer/max"]) == (0.01, 0.03)
    assert by["heads"]["n"] == 1 and by["heads"]["not_ok"] == 1 and by["heads"]["chamfer/std"] == 0.0
    assert by["feet"]["n"] == 0 and by["feet"]["chamfer/mean"] is None
    csv_path, md = write_group_table(rows, "data.category", tmp_path / "results", ["chamfer"])
    assert (csv_path.name, md.name) == ("results_by_data_category.csv", "results_by_data_category.md")
    text = md.read_text()
    assert "0.02 ± 0.014 [0.01, 0.03]" in text and "1 (+1 not ok)" in text and "0 (+1 not ok)" in text
    with pytest.raises(ConfigError, match="no run has the override 'model.width'"):
        group_summary(rows, "model.width")
    from deepcurrents.results import picture_sheet

    with pytest.raises(ConfigError, match="no run has a surface/comparison.png"):
        picture_sheet(rows, tmp_path / "pics.png")
    (tmp_path / "0" / "surface").mkdir()
    import matplotlib.pyplot as plt

    plt.imsave(tmp_path / "0" / "surface" / "comparison.png", np.full((40, 60, 3), 0.5))
    assert picture_sheet(rows, tmp_path / "pics.png").stat().st_size > 1000
