"""Figure 5 of the paper from a shape-space checkpoint: `python src/interpolate.py ckpt=path/to/last.ckpt`.

For two training shapes a and b of the checkpoint's category, a steps × steps grid: column j interpolates the
boundary loops linearly (vertex by vertex: loop i is the same anatomical boundary in every mesh), row i the
identity codes; every cell is meshed from the network (`deepcurrents.meshing.extract_surface`) and drawn with
its interpolated boundary curve. Also a strip of boundary-only edits: shape a's code with one loop rescaled
about its centroid. The config comes from the checkpoint; the loops from its prepared category.

Options (key=value): a (0), b (1), steps (5), out (<ckpt dir>/../interpolation), resolution (64),
loop (0: the loop the strip edits), scales (0.8,0.9,1.0,1.1,1.2), view (25,-60: elevation, azimuth),
category (the category a and b come from; default and only allowed value: the checkpoint's),
sharpness_samples (32768; 0 skips the sharpness of the cells).
Writes grid.png, strip.png and metrics.json (faces, boundary error and sharpness of every cell: the ratio of the
mass-derived area to the mesh area and the share of |ω| mass within data.sharpness_radius of the mesh; the
grid's interpolated cells beside its corner cells, the training shapes, as `sharpness`).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the package lives beside this script

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.errors import ConfigError
from deepcurrents.utils.atomic import save_figure_atomic, write_metrics_json

KEYS = {"ckpt": "text", "category": "text", "a": "index", "b": "index", "steps": "count", "out": "text",
        "resolution": "resolution", "loop": "index", "scales": "numbers", "view": "numbers",
        "sharpness_samples": "index"}


def parse(argv: list[str]) -> dict:
    return parse_key_values(argv, KEYS, ("ckpt",), "python src/interpolate.py ckpt=path/to/last.ckpt [a=0 b=1 steps=5 out=...]")


def mesh_cell(field, code, loops, cfg, resolution, sharpness_samples: int = 0):
    """Mesh one (code, loops) cell: (vertices, faces, metrics): faces, boundary error and, with
    `sharpness_samples`, the sharpness measures (`deepcurrents.shape_space_measures`). An empty mesh if the
    current has no surface."""
    from deepcurrents.mesh_comparison import boundary_error
    from deepcurrents.meshing import PAPER_PRUNE_DELTA
    from deepcurrents.shape_space_evaluation import cell_sharpness, decode_surface
    from deepcurrents.shape_space_measures import DEFAULT_SHARPNESS_RADIUS

    mesh = cfg.get("mesh") or {}
    v, f, one, seg = decode_surface(field, code, loops, cfg.data.mesh_bounds, resolution,
                                    float(mesh.get("prune_delta", PAPER_PRUNE_DELTA)),
                                    bool(mesh.get("trim_outside_boundary", True)))
    if len(f) == 0:
        print("  no surface")
        return v, f, {"mesh_faces": 0}
    m = {"mesh_faces": len(f), **boundary_error(v, f, seg.numpy())}
    if sharpness_samples:
        radius = float(cfg.data.get("sharpness_radius", DEFAULT_SHARPNESS_RADIUS))
        m.update(cell_sharpness(one, seg, (v, f), tuple(cfg.data.domain), sharpness_samples, radius))
    return v, f, m


def grid_sharpness(cells: list[dict]) -> dict:
    """Mean sharpness of the grid's corner cells (training codes at training loops) and of the other cells."""
    import numpy as np

    out = {}
    for name, keep in (("corners", lambda c: c["code_t"] in (0.0, 1.0) and c["code_t"] == c["boundary_t"]),
                       ("interp", lambda c: not (c["code_t"] in (0.0, 1.0) and c["code_t"] == c["boundary_t"]))):
        for k in ("mass_to_mesh_area", "mass_near_mesh_share"):
            vals = [c[k] for c in cells if keep(c) and np.isfinite(c.get(k, np.nan))]
            if vals:
                out[f"{name}/{k}"] = float(np.mean(vals))
    return out


def interpolate(argv: list[str]) -> dict:
    import matplotlib.pyplot as plt
    import numpy as np
    import torch

    from deepcurrents.checkpoint import load_shape_space
    from deepcurrents.data.augmentation import scale_loop
    from deepcurrents.data.prepared import PreparedCategory
    from deepcurrents.render import draw_surface
    from deepcurrents.shape_space_measures import DEFAULT_SHARPNESS_SAMPLES

    args = parse(argv)
    ckpt = Path(args["ckpt"])
    field, cfg = load_shape_space(ckpt, args.get("category"))
    a, b, steps = args.get("a", 0), args.get("b", 1), args.get("steps", 5)
    resolution, which = args.get("resolution", 64), args.get("loop", 0)
    scales = args.get("scales", [0.8, 0.9, 1.0, 1.1, 1.2])
    view = tuple(args.get("view", [25.0, -60.0]))
    sharp_n = args.get("sharpness_samples", DEFAULT_SHARPNESS_SAMPLES)
    for name, i in (("a", a), ("b", b)):
        if not 0 <= i < field.num_shapes:
            raise ConfigError(f"{name}={i} is out of range: the checkpoint has {field.num_shapes} training shapes "
                              f"(0..{field.num_shapes - 1}) of {cfg.data.category}")
    if steps < 2:
        raise ConfigError(f"steps={steps}: need at least 2 (the two shapes themselves)")
    if min(scales) <= 0:
        raise ConfigError(f"scales={','.join(f'{s:g}' for s in scales)}: loop scales must be positive")
    if len(view) != 2:
        raise ConfigError(f"view={','.join(f'{s:g}' for s in view)}: must be two angles, elevation,azimuth")
    if not 0 <= which < field.num_loops:
        raise ConfigError(f"loop={which} is out of range: the shapes have {field.num_loops} loops")
    category = PreparedCategory(cfg.data.root, cfg.data.category)  # one category per checkpoint: a, b share it
    if category.n_loops != field.num_loops:
        raise ConfigError(f"{cfg.data.category} under {cfg.data.root} has {category.n_loops} loops per mesh but the "
                          f"checkpoint was trained with {field.num_loops}")
    out = Path(args.get("out") or ckpt.parent.parent / "interpolation")  # created by its first finished file
    items = [category[a], category[b]]
    loops = [[it["vertices"][lp].double() for lp in it["loops"]] for it in items]
    field = field.double()
    codes = field.codes.weight.detach()[[a, b]]
    # One frame for every cell: the box around both shapes.
    ref = torch.cat([it["vertices"] for it in items]).double().numpy()
    centre = 0.5 * (ref.min(0) + ref.max(0))
    lim = 0.4 * float((ref.max(0) - ref.min(0)).max())  # half the extent, tightened: 3-D axes shrink the box
    ts = np.linspace(0.0, 1.0, steps)
    report = {"ckpt": str(ckpt), "category": cfg.data.category, "a": a, "b": b, "grid_cells": [], "strip_cells": []}

    def draw(ax, v, f, lps, title):
        draw_surface(ax, v - centre if len(v) else v, f, [lp.numpy() - centre for lp in lps], view, lim, title)

    print(f"{ckpt}: {cfg.data.category} shapes {a} and {b}, {steps}×{steps} grid at resolution {resolution} -> {out}")
    fig = plt.figure(figsize=(2.6 * steps, 2.6 * steps + 0.5), dpi=100)
    for r, s in enumerate(ts):  # rows: identity codes
        code = (1 - s) * codes[0] + s * codes[1]
        for c, t in enumerate(ts):  # columns: boundaries
            lps = [(1 - t) * la + t * lb for la, lb in zip(*loops)]
            v, f, m = mesh_cell(field, code, lps, cfg, resolution, sharp_n)
            report["grid_cells"].append({"code_t": float(s), "boundary_t": float(t), **m})
            ax = fig.add_subplot(steps, steps, r * steps + c + 1, projection="3d")
            draw(ax, v, f, lps, f"code {s:.2f}, Γ {t:.2f}" + ("" if len(f) else " (empty)"))
    fig.suptitle(f"{cfg.data.category}: rows interpolate identity codes {a}→{b},\ncolumns boundaries {a}→{b}",
                 fontsize=9 if steps < 4 else 12)
    fig.tight_layout()
    save_figure_atomic(fig, out / "grid.png")
    plt.close(fig)

    fig = plt.figure(figsize=(2.6 * len(scales), 3.1), dpi=100)
    for k, sc in enumerate(scales):  # boundary-only edit: shape a's code, loop `which` rescaled
        lps = list(loops[0])
        lps[which] = scale_loop(lps[which], torch.tensor([sc, sc], dtype=torch.float64))
        v, f, m = mesh_cell(field, codes[0], lps, cfg, resolution)
        report["strip_cells"].append({"scale": sc, **m})
        draw(fig.add_subplot(1, len(scales), k + 1, projection="3d"), v, f, lps, f"loop {which} ×{sc:g}")
    fig.suptitle(f"{cfg.data.category} shape {a}: boundary-only edits (same identity code)")
    fig.tight_layout()
    save_figure_atomic(fig, out / "strip.png")
    plt.close(fig)
    report["sharpness"] = grid_sharpness(report["grid_cells"])
    write_metrics_json(out / "metrics.json", report)
    errs = [m["boundary_error"] for m in report["grid_cells"] + report["strip_cells"] if "boundary_error" in m]
    sh = report["sharpness"]
    if sh:
        print(f"  sharpness (mass near the mesh, mass/mesh area): corners {sh['corners/mass_near_mesh_share']:.3f}, "
              f"{sh['corners/mass_to_mesh_area']:.3f}; interpolated cells {sh['interp/mass_near_mesh_share']:.3f}, "
              f"{sh['interp/mass_to_mesh_area']:.3f}")
    print(f"  {len(errs)} cells meshed; boundary error mean {np.mean(errs) if errs else float('nan'):.4f}, "
          f"max {np.max(errs) if errs else float('nan'):.4f}; wrote {out / 'grid.png'}, {out / 'strip.png'}")
    return {**report, "grid": out / "grid.png", "strip": out / "strip.png"}


if __name__ == "__main__":
    run_script(interpolate, sys.argv[1:], __doc__)
