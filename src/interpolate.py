"""Figure 5 of the paper from a shape-space checkpoint: `python src/interpolate.py ckpt=path/to/last.ckpt`.

For two training shapes a and b of the checkpoint's category, a steps × steps grid: column j interpolates the
boundary loops linearly (vertex by vertex: loop i is the same anatomical boundary in every mesh), row i the
identity codes; every cell is meshed from the network (`deepcurrents.meshing.extract_surface`) and drawn with
its interpolated boundary curve. Also a strip of boundary-only edits: shape a's code with one loop rescaled
about its centroid. The config comes from the checkpoint; the loops from its prepared category.

Options (key=value): a (0), b (1), steps (5), out (<ckpt dir>/../interpolation), resolution (64),
loop (0: the loop the strip edits), scales (0.8,0.9,1.0,1.1,1.2), view (25,-60: elevation, azimuth),
category (the category a and b come from; default and only allowed value: the checkpoint's).
Writes grid.png, strip.png and metrics.json (boundary error and faces of every cell).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the package lives beside this script

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.errors import ConfigError
from deepcurrents.utils.atomic import save_figure_atomic, write_metrics_json

KEYS = {"ckpt": "text", "category": "text", "a": "index", "b": "index", "steps": "count", "out": "text",
        "resolution": "resolution", "loop": "index", "scales": "numbers", "view": "numbers"}


def parse(argv: list[str]) -> dict:
    return parse_key_values(argv, KEYS, ("ckpt",), "python src/interpolate.py ckpt=path/to/last.ckpt [a=0 b=1 steps=5 out=...]")


def mesh_cell(field, code, loops, cfg, resolution):
    """Mesh one (code, loops) cell: (vertices, faces, metrics). An empty mesh if the current has no surface."""
    import numpy as np
    import torch

    from deepcurrents.data.reconstruction import orient_like_current
    from deepcurrents.geometry.biot_savart import loops_to_segments
    from deepcurrents.mesh_comparison import boundary_error
    from deepcurrents.meshing import MeshingError, extract_surface
    from deepcurrents.models.shape_space import FixedCondition

    with torch.no_grad():
        cond = field.condition(code[None], [lp[None] for lp in loops])
    one = FixedCondition(field, cond)
    seg = loops_to_segments(loops)
    mesh = cfg.get("mesh") or {}
    try:
        surf = extract_surface(one, seg, resolution, tuple(cfg.data.mesh_bounds), float(mesh.get("prune_delta", 5e-3)),
                               bool(mesh.get("trim_outside_boundary", True)), boundary_vertices=torch.cat(loops))
    except MeshingError as e:
        print(f"  no surface: {e}")
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), {"mesh_faces": 0}
    v = np.asarray(surf.mesh.vertices)
    f = orient_like_current(one, seg, v, np.asarray(surf.mesh.faces))
    m = {"mesh_faces": len(f), **boundary_error(v, f, seg.numpy())}
    return v, f, m


def interpolate(argv: list[str]) -> dict:
    import matplotlib.pyplot as plt
    import numpy as np
    import torch

    from deepcurrents.checkpoint import load_shape_space
    from deepcurrents.data.augmentation import scale_loop
    from deepcurrents.data.prepared import PreparedCategory
    from deepcurrents.render import draw_surface

    args = parse(argv)
    ckpt = Path(args["ckpt"])
    field, cfg = load_shape_space(ckpt, args.get("category"))
    a, b, steps = args.get("a", 0), args.get("b", 1), args.get("steps", 5)
    resolution, which = args.get("resolution", 64), args.get("loop", 0)
    scales = args.get("scales", [0.8, 0.9, 1.0, 1.1, 1.2])
    view = tuple(args.get("view", [25.0, -60.0]))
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
            v, f, m = mesh_cell(field, code, lps, cfg, resolution)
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
    write_metrics_json(out / "metrics.json", report)
    errs = [m["boundary_error"] for m in report["grid_cells"] + report["strip_cells"] if "boundary_error" in m]
    print(f"  {len(errs)} cells meshed; boundary error mean {np.mean(errs) if errs else float('nan'):.4f}, "
          f"max {np.max(errs) if errs else float('nan'):.4f}; wrote {out / 'grid.png'}, {out / 'strip.png'}")
    return {**report, "grid": out / "grid.png", "strip": out / "strip.png"}


if __name__ == "__main__":
    run_script(interpolate, sys.argv[1:], __doc__)
