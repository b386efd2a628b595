"""Figure 5 from a shape-space field: a code × boundary interpolation grid between two training shapes and a
strip of boundary-only edits, each cell meshed from the network and measured (`src/interpolate.py` is its CLI).

Column j interpolates the boundary loops linearly (vertex by vertex: loop i is the same anatomical boundary in
every mesh), row i the identity codes; every cell is meshed (`deepcurrents.evaluation.shape_space.decode_surface`)
and drawn with its interpolated boundary curve. The strip: shape a's code with one loop rescaled about its
centroid. Writes grid.png, strip.png and metrics.json (faces, boundary error and sharpness of every cell).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import torch

from deepcurrents.applications import eval_settings_of
from deepcurrents.config.evaluation import DEFAULT_SHARPNESS_SAMPLES
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.data.prepared import PreparedCategory
from deepcurrents.errors import ConfigError
from deepcurrents.evaluation.shape_space import SHARPNESS_KEYS, cell_sharpness, decode_surface, decoded_rims
from deepcurrents.geometry.loops import blend_loops, scale_loop
from deepcurrents.mesh_comparison import boundary_error
from deepcurrents.render import draw_surface
from deepcurrents.surface_rims import rim_caption
from deepcurrents.utils.atomic import save_figure_atomic, write_metrics_json

# Figure 5's defaults: a 5 × 5 grid, cells at 64³, the strip's loop scales and the 3-D view (elevation, azimuth).
DEFAULT_STEPS = 5
DEFAULT_RESOLUTION = 64
DEFAULT_SCALES = (0.8, 0.9, 1.0, 1.1, 1.2)
DEFAULT_VIEW = (25.0, -60.0)


def mesh_cell(field, code, loops, cfg, resolution, sharpness_samples: int = 0, what: str = "a cell"):
    """Mesh one (code, loops) cell: (vertices, faces, metrics): faces, boundary error, the rim check
    (`decoded_rims`, its warning lines under ``surface_warnings``) and, with `sharpness_samples`, the sharpness
    measures (`deepcurrents.shape_space_measures`). An empty mesh if the current has no surface."""
    mesh = MeshSettings.from_config(cfg.get("mesh"))
    v, f, one, seg = decode_surface(field, code, loops, cfg.data.mesh_bounds, resolution, mesh.prune_delta,
                                    mesh.trim_outside_boundary, level_blend_radius=mesh.level_blend_radius)
    if len(f) == 0:
        print("  no surface")
        return v, f, {"mesh_faces": 0}
    m = {"mesh_faces": len(f), **boundary_error(v, f, seg.numpy()),
         **decoded_rims((v, f), loops, cfg.data.mesh_bounds, resolution, what=what)}
    if sharpness_samples:
        radius = eval_settings_of(cfg).sharpness_radius
        m.update(cell_sharpness(one, seg, (v, f), tuple(cfg.data.domain), sharpness_samples, radius))
    return v, f, m


def grid_sharpness(cells: list[dict]) -> dict:
    """Mean sharpness of the grid's corner cells (training codes at training loops) and of the other cells."""
    out = {}
    for name, keep in (("corners", lambda c: c["code_t"] in (0.0, 1.0) and c["code_t"] == c["boundary_t"]),
                       ("interp", lambda c: not (c["code_t"] in (0.0, 1.0) and c["code_t"] == c["boundary_t"]))):
        for k in SHARPNESS_KEYS:
            vals = [c[k] for c in cells if keep(c) and np.isfinite(c.get(k, np.nan))]
            if vals:
                out[f"{name}/{k}"] = float(np.mean(vals))
    return out


def check_figure5_args(field, cfg, a: int, b: int, steps: int, which: int, scales, view) -> None:
    """One clear error for shape indices, grid size, loop, scales or view a figure cannot be drawn with."""
    for name, i in (("a", a), ("b", b)):
        if not 0 <= i < field.num_shapes:
            raise ConfigError(f"{name}={i} is out of range: the checkpoint has {field.num_shapes} training shapes "
                              f"(0..{field.num_shapes - 1}) of {cfg.data.category}")
    if a == b:
        raise ConfigError(f"a={a}, b={b}: the grid interpolates between two different shapes")
    if steps < 2:
        raise ConfigError(f"grid={steps}: need at least 2 (the two shapes themselves)")
    if min(scales) <= 0:
        raise ConfigError(f"scales={','.join(f'{s:g}' for s in scales)}: loop scales must be positive")
    if len(view) != 2:
        raise ConfigError(f"view={','.join(f'{s:g}' for s in view)}: must be two angles, elevation,azimuth")
    if not 0 <= which < field.num_loops:
        raise ConfigError(f"loop={which} is out of range: the shapes have {field.num_loops} loops")


def figure5(field, cfg, out: Path, a: int = 0, b: int = 1, steps: int = DEFAULT_STEPS,
            resolution: int = DEFAULT_RESOLUTION, which: int = 0, scales=DEFAULT_SCALES, view=DEFAULT_VIEW,
            sharp_n: int = DEFAULT_SHARPNESS_SAMPLES, label: str = "") -> dict:
    """Draw grid.png and strip.png into `out` and write metrics.json; returns the report (cells, sharpness).

    field: a `ShapeSpaceField` and cfg its run config (`load_shape_space`); a, b: training shapes; steps: grid
    size; which: the loop the strip rescales by each of `scales`; sharp_n: sharpness samples per cell (0: none).
    """
    check_figure5_args(field, cfg, a, b, steps, which, scales, view)
    view = tuple(view)
    category = PreparedCategory(cfg.data.root, cfg.data.category)  # one category per checkpoint: a, b share it
    if category.n_loops != field.num_loops:
        raise ConfigError(f"{cfg.data.category} under {cfg.data.root} has {category.n_loops} loops per mesh but the "
                          f"checkpoint was trained with {field.num_loops}")
    items = [category[a], category[b]]
    loops = [[it["vertices"][lp].double() for lp in it["loops"]] for it in items]
    field = field.double()
    codes = field.codes.weight.detach()[[a, b]]
    # One frame for every cell: the box around both shapes.
    ref = torch.cat([it["vertices"] for it in items]).double().numpy()
    centre = 0.5 * (ref.min(0) + ref.max(0))
    lim = 0.4 * float((ref.max(0) - ref.min(0)).max())  # half the extent, tightened: 3-D axes shrink the box
    ts = np.linspace(0.0, 1.0, steps)
    report = {"ckpt": label, "category": cfg.data.category, "a": a, "b": b, "grid_cells": [], "strip_cells": [],
              "surface_warnings": []}

    def draw(ax, v, f, lps, title):
        draw_surface(ax, v - centre if len(v) else v, f, [lp.numpy() - centre for lp in lps], view, lim, title)

    fig = plt.figure(figsize=(2.6 * steps, 2.6 * steps + 0.5), dpi=100)
    for r, s in enumerate(ts):  # rows: identity codes
        code = (1 - s) * codes[0] + s * codes[1]
        for c, t in enumerate(ts):  # columns: boundaries
            lps = blend_loops(*loops, t)
            v, f, m = mesh_cell(field, code, lps, cfg, resolution, sharp_n, f"the cell code {s:.2f}, Γ {t:.2f}")
            report["surface_warnings"] += m.pop("surface_warnings", [])
            report["grid_cells"].append({"code_t": float(s), "boundary_t": float(t), **m})
            ax = fig.add_subplot(steps, steps, r * steps + c + 1, projection="3d")
            draw(ax, v, f, lps, f"code {s:.2f}, Γ {t:.2f}" + (rim_caption(m) if len(f) else " (empty)"))
    fig.suptitle(f"{cfg.data.category}: rows interpolate identity codes {a}→{b},\ncolumns boundaries {a}→{b}",
                 fontsize=9 if steps < 4 else 12)
    fig.tight_layout()
    save_figure_atomic(fig, out / "grid.png")
    plt.close(fig)

    fig = plt.figure(figsize=(2.6 * len(scales), 3.1), dpi=100)
    for k, sc in enumerate(scales):  # boundary-only edit: shape a's code, loop `which` rescaled
        lps = list(loops[0])
        lps[which] = scale_loop(lps[which], torch.tensor([sc, sc], dtype=torch.float64))
        v, f, m = mesh_cell(field, codes[0], lps, cfg, resolution, what=f"the strip cell loop {which} ×{sc:g}")
        report["surface_warnings"] += m.pop("surface_warnings", [])
        report["strip_cells"].append({"scale": sc, **m})
        draw(fig.add_subplot(1, len(scales), k + 1, projection="3d"), v, f, lps,
             f"loop {which} ×{sc:g}" + rim_caption(m))
    fig.suptitle(f"{cfg.data.category} shape {a}: boundary-only edits (same identity code)")
    fig.tight_layout()
    save_figure_atomic(fig, out / "strip.png")
    plt.close(fig)
    report["sharpness"] = grid_sharpness(report["grid_cells"])
    write_metrics_json(out / "metrics.json", report)
    return {**report, "grid": out / "grid.png", "strip": out / "strip.png"}


