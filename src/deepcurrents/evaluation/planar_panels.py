"""Figure 1: the planar current between two points — f as a density, α as arrows, and |ω| where it concentrates."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from deepcurrents.data.planar import segment_points, semicircle_points
from deepcurrents.render import save_figure

# Arrows of α drawn per axis (the grid is subsampled to this many).
QUIVER_PER_AXIS = 21
# |ω| is shown on a log scale over this many decades below its maximum (the concentrated current spans a few).
DENSITY_DECADES = 3.0


def _draw_f_and_alpha(ax, s: dict, start, end, title: str | None) -> None:
    c = s["coords"]
    ext = (c[0], c[-1], c[0], c[-1])
    f = s["f"]
    lim = np.percentile(np.abs(f - np.median(f)), 99) or 1.0
    ax.imshow(f - np.median(f), origin="lower", extent=ext, cmap="coolwarm", vmin=-lim, vmax=lim)
    step = max(1, len(c) // QUIVER_PER_AXIS)
    sl = slice(step // 2, None, step)
    a = s["alpha"][sl, sl]
    norm = np.linalg.norm(a, axis=-1, keepdims=True).clip(1e-12)
    xx, yy = np.meshgrid(c[sl], c[sl])
    ax.quiver(xx, yy, a[..., 0] / norm[..., 0], a[..., 1] / norm[..., 0], color="k", alpha=0.6,
              scale=QUIVER_PER_AXIS * 1.6, width=0.004)
    ax.plot(*np.stack([start, end]).T, "o", color="k", ms=5)
    ax.set_title(title or "f (density) and α (arrows)", fontsize=9)


def _draw_density(ax, s: dict, start, end, curves: dict, title: str | None) -> None:
    c = s["coords"]
    ext = (c[0], c[-1], c[0], c[-1])
    d = np.linalg.norm(s["omega"], axis=-1)
    top = d.max() if d.max() > 0 else 1.0
    ax.imshow(np.log10(d.clip(top * 10 ** -DENSITY_DECADES)), origin="lower", extent=ext, cmap="magma")
    for name, style in curves.items():
        pts = segment_points(start, end) if name == "segment" else semicircle_points(start, end)
        ax.plot(pts[:, 0], pts[:, 1], style, lw=0.8, label=name)
    ax.plot(*np.stack([start, end]).T, "o", color="w", ms=4)
    ax.set_title(title or "|ω| (log)", fontsize=9)


def draw_planar_panel(s: dict, start, end, path, title: str = "") -> Path:
    """One run's panel: f with α, and |ω| with the straight and semicircular candidates dashed."""
    fig, axes = plt.subplots(1, 2, figsize=(8, 4))
    _draw_f_and_alpha(axes[0], s, start, end, None)
    _draw_density(axes[1], s, start, end, {"segment": "c--", "semicircle": "w:"}, None)
    for ax in axes:
        ax.set_xticks([]), ax.set_yticks([])
    if title:
        fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


def figure1(run_dirs: dict[str, Path], path) -> Path:
    """Figure 1 from planar runs: one row per metric {label: run folder with surface/field.npz}."""
    fig, axes = plt.subplots(len(run_dirs), 2, figsize=(8, 4 * len(run_dirs)), squeeze=False)
    for row, (label, run) in enumerate(run_dirs.items()):
        z = np.load(Path(run) / "surface" / "field.npz")
        s = {k: z[k] for k in ("coords", "f", "alpha", "omega")}
        _draw_f_and_alpha(axes[row, 0], s, z["start"], z["end"], f"{label}: f and α")
        _draw_density(axes[row, 1], s, z["start"], z["end"], {"segment": "c--", "semicircle": "w:"},
                      f"{label}: |ω| (log)\ndashed: segment, dotted: semicircle")
    for ax in axes.ravel():
        ax.set_xticks([]), ax.set_yticks([])
    return save_figure(fig, path)
