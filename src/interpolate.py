"""Figure 5 of the paper from a shape-space checkpoint: `python src/interpolate.py ckpt=path/to/last.ckpt`.

For two training shapes a and b of the checkpoint's category, a grid × grid table: column j interpolates the
boundary loops linearly (vertex by vertex: loop i is the same anatomical boundary in every mesh), row i the
identity codes; every cell is meshed from the network and drawn with its interpolated boundary curve. Also a
strip of boundary-only edits: shape a's code with one loop rescaled about its centroid. The config comes from
the checkpoint; the loops from its prepared category. The figure itself: `deepcurrents.figures.interpolation`.

Options (key=value): a (0), b (1), grid (5: cells per side), out (<ckpt dir>/../interpolation), resolution (64),
loop (0: the loop the strip edits), scales (0.8,0.9,1.0,1.1,1.2), view (25,-60: elevation, azimuth),
category (the category a and b come from; default and only allowed value: the checkpoint's),
sharpness_samples (the run's eval.sharpness_samples, 32768 by default; 0 skips the sharpness of the cells).
Writes grid.png, strip.png and metrics.json (faces, boundary error and sharpness of every cell: the ratio of the
mass-derived area to the mesh area, the share of |ω| mass within eval.sharpness_radius of the mesh and the
share of the mesh's area outside its largest component; the
grid's interpolated cells beside its corner cells, the training shapes, as `sharpness`).
"""

import sys
from pathlib import Path

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.rules import TEXT, Count, Numbers
from deepcurrents.config.settings import argument_rules

KEYS = {"ckpt": TEXT, "category": TEXT, "a": Count(0), "b": Count(0), "grid": Count(1), "out": TEXT,
        **argument_rules(MeshSettings, "resolution"), "loop": Count(0), "scales": Numbers(), "view": Numbers(),
        "sharpness_samples": Count(0)}


def parse(argv: list[str]) -> dict:
    return parse_key_values(argv, KEYS, ("ckpt",), "python src/interpolate.py ckpt=path/to/last.ckpt [a=0 b=1 grid=5 out=...]")


def interpolate(argv: list[str]) -> dict:
    from deepcurrents.checkpoint import check_checkpoint_file

    args = parse(argv)
    ckpt = check_checkpoint_file(args["ckpt"])  # before the imports of torch and the renderer
    import numpy as np

    from deepcurrents.applications import eval_settings_of
    from deepcurrents.checkpoint import load_shape_space
    from deepcurrents.figures.interpolation import (
        DEFAULT_RESOLUTION,
        DEFAULT_SCALES,
        DEFAULT_STEPS,
        DEFAULT_VIEW,
        check_figure5_args,
        figure5,
    )

    field, cfg = load_shape_space(ckpt, args.get("category"))
    a, b, steps = args.get("a", 0), args.get("b", 1), args.get("grid", DEFAULT_STEPS)
    resolution, which = args.get("resolution", DEFAULT_RESOLUTION), args.get("loop", 0)
    scales, view = args.get("scales", list(DEFAULT_SCALES)), args.get("view", list(DEFAULT_VIEW))
    check_figure5_args(field, cfg, a, b, steps, which, scales, view)
    out = Path(args.get("out") or ckpt.parent.parent / "interpolation")  # created by its first finished file
    print(f"{ckpt}: {cfg.data.category} shapes {a} and {b}, {steps}×{steps} grid at resolution {resolution} -> {out}")
    report = figure5(field, cfg, out, a, b, steps, resolution, which, scales, view,
                     args.get("sharpness_samples", eval_settings_of(cfg).sharpness_samples), label=str(ckpt))
    errs = [m["boundary_error"] for m in report["grid_cells"] + report["strip_cells"] if "boundary_error" in m]
    sh = report["sharpness"]
    if sh:
        print(f"  sharpness (mass near the mesh, mass/mesh area): corners {sh['corners/mass_near_mesh_share']:.3f}, "
              f"{sh['corners/mass_to_mesh_area']:.3f}; interpolated cells {sh['interp/mass_near_mesh_share']:.3f}, "
              f"{sh['interp/mass_to_mesh_area']:.3f}")
        print(f"  loose pieces (area outside each cell's largest component): corners "
              f"{sh.get('corners/stray_area_share', float('nan')):.3f}, interpolated cells "
              f"{sh.get('interp/stray_area_share', float('nan')):.3f}")
    print(f"  {len(errs)} cells meshed; boundary error mean {np.mean(errs) if errs else float('nan'):.4f}, "
          f"max {np.max(errs) if errs else float('nan'):.4f}; wrote {report['grid']}, {report['strip']}")
    return report


if __name__ == "__main__":
    run_script(interpolate, sys.argv[1:], __doc__)
