"""Two bodies interpolated part by part through a stitched shape space (issue 19):
`python src/blend_bodies.py spaces=multirun/stitch_space a=0 b=1`.

The part shape spaces (`python src/train.py -m --config-dir sweeps --config-name stitch_space`) each have a code
per body and read their part's loops. At each t of `steps` values from 0 to 1 every part is decoded from the blend
(1 − t) z_a + t z_b of its two codes at the blend of its two bodies' loops (vertex by vertex, in the source frame,
so pose blends too), in its frame blended alike; the parts that share a seam read one blended curve, and are
welded along it (`deepcurrents.stitching.space`). Nothing is refit.

Options (key=value): spaces (required: the part shape spaces, a sweep folder or run folders, comma-separated),
a (0), b (1): the two bodies, steps (5: values of t, both ends included), resolution (128: the decoding grid per
axis), out (<first spaces folder>/blend_<a>_<b>), samples (100000: points per mesh for the end bodies' Chamfer).
Writes blend.png (one column per t, front above side), body_t<t>.ply for every t and report.json: per t the
welded mesh's checks and per seam the gaps before welding beside the grid spacing and the normal angles; at
t = 0 and 1 the Chamfer to the source bodies a and b. A t whose parts cannot be welded (a part decoded too coarsely,
e.g. two of its openings run together) is said in the report and the log, its parts written unwelded as
parts_t<t>.ply and drawn as decoded; the other steps go on.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the package lives beside this script

from deepcurrents.cli import parse_key_values, run_script

KEYS = {"spaces": "text", "a": "index", "b": "index", "steps": "count", "resolution": "resolution", "out": "text",
        "samples": "count"}
DEFAULT_STEPS = 5
# Front (Anny faces −y) and left side, as src/assemble.py draws a body.
BLEND_VIEWS = ((0, -90), (0, 0))
# Each body has ~10⁵ faces, drawn whole (a random subset would speckle the surface, as src/assemble.py notes).
BLEND_RENDER_FACES = 400_000


def parse(argv: list[str]) -> dict:
    from deepcurrents.errors import ConfigError

    args = parse_key_values(argv, KEYS, ("spaces",), "python src/blend_bodies.py spaces=multirun/stitch_space a=0 b=1")
    if args.get("a", 0) == args.get("b", 1):
        raise ConfigError(f"a={args.get('a', 0)} and b={args.get('b', 1)}: blend two different bodies")
    if args.get("steps", DEFAULT_STEPS) < 2:
        raise ConfigError(f"steps={args['steps']}: at least 2 (both ends)")
    return args


def unwelded(parts: dict) -> tuple:
    """The parts {name: (vertices, faces)} as one mesh, side by side and not joined: (vertices, faces)."""
    import numpy as np

    offsets = np.cumsum([0] + [len(v) for v, _ in parts.values()])
    return (np.concatenate([v for v, _ in parts.values()]),
            np.concatenate([f + o for (_, f), o in zip(parts.values(), offsets)]))


def render_strip(path: Path, bodies: list, seams: list, titles: list[str], caption: str) -> Path:
    """One column per body, one row per view (BLEND_VIEWS), every panel framed alike (the union of the bodies)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from deepcurrents.render import draw_surface, save_figure

    allv = np.concatenate([v for v, _ in bodies])
    centre = 0.5 * (allv.min(0) + allv.max(0))
    lim = 0.5 * float((allv.max(0) - allv.min(0)).max()) * 1.05
    fig = plt.figure(figsize=(3.2 * len(bodies), 3.4 * len(BLEND_VIEWS) + 0.6), dpi=110)
    for r, view in enumerate(BLEND_VIEWS):
        for c, ((v, f), polys, title) in enumerate(zip(bodies, seams, titles)):
            ax = fig.add_subplot(len(BLEND_VIEWS), len(bodies), r * len(bodies) + c + 1, projection="3d")
            draw_surface(ax, v - centre, f, [p - centre for p in polys], view, lim, title if r == 0 else None,
                         BLEND_RENDER_FACES)
    return save_figure(fig, path, caption, 10)


def blend(argv: list[str]) -> dict:
    args = parse(argv)  # the arguments first: a refused one costs no imports
    import numpy as np
    import trimesh

    from deepcurrents.errors import ConfigError
    from deepcurrents.mesh_comparison import compare_meshes
    from deepcurrents.stitching.assembly import BODY_FSCORE_TAU, AssemblyError, join_parts
    from deepcurrents.stitching.seams import prepared_body
    from deepcurrents.stitching.space import (
        DEFAULT_DECODE_RESOLUTION,
        blended_body,
        check_body,
        find_part_spaces,
    )
    from deepcurrents.stitching.weld import mesh_report, weld_parts
    from deepcurrents.utils.atomic import export_mesh_atomic, write_metrics_json

    paths = [Path(p) for p in args["spaces"].split(",") if p]
    spaces = find_part_spaces(paths)
    a, b = args.get("a", 0), args.get("b", 1)
    check_body(spaces, a, "a")
    check_body(spaces, b, "b")
    steps, resolution = args.get("steps", DEFAULT_STEPS), args.get("resolution", DEFAULT_DECODE_RESOLUTION)
    out = Path(args.get("out") or paths[0] / f"blend_{a}_{b}")
    if out.exists() and any(out.iterdir()):
        raise ConfigError(f"out={out} exists and is not empty: give another out= (nothing is overwritten)")
    root = next(iter(spaces.values())).root
    print(f"bodies {a} and {b} blended part by part through {len(spaces)} part shape spaces, {steps} steps at "
          f"{resolution}³ -> {out}")
    sources = {}
    for end in (a, b):
        parts, _, polylines = prepared_body(root, end, list(spaces))
        welded = weld_parts(parts, polylines)
        sources[end] = (welded.vertices, welded.faces)
    out.mkdir(parents=True, exist_ok=True)
    rows, bodies, seam_polys, titles = [], [], [], []
    for t in np.linspace(0.0, 1.0, steps):
        t = float(t)
        parts, loops, polylines, spacing = blended_body(spaces, a, b, t, resolution)
        try:
            welded, cleaning, seam_rows = join_parts(parts, loops, polylines, spacing)
        except AssemblyError as err:  # a part too coarse to weld (two openings run together): said, drawn unwelded
            v, f = unwelded(parts)
            row, title, ply = {"t": t, "welded": None, "error": str(err)}, f"t = {t:.2f}: not welded", "parts"
            line = f"not welded ({err}); its parts drawn as decoded"
        else:
            v, f = welded.vertices, welded.faces
            check = mesh_report(v, f)
            row = {"t": t, "welded": check, "seams": seam_rows, "cleaning": cleaning,
                   "worst_gap_to_grid": max(max(s["gap_before_welding"][p] / s["grid_spacing"][p] for p in s["parts"])
                                            for s in seam_rows.values())}
            title = (f"t = {t:.2f}: {'watertight' if check['watertight'] else 'open'}, χ = "
                     f"{check['euler_characteristic']}")
            ply = "body"
            line = (f"{check['faces']} faces, watertight {check['watertight']}, χ {check['euler_characteristic']}; "
                    f"worst seam gap {row['worst_gap_to_grid']:.2f} grid spacings")
            if t in (0.0, 1.0):
                end = a if t == 0.0 else b
                ch = compare_meshes(*sources[end], v, f, args.get("samples", 100_000), tau=BODY_FSCORE_TAU)
                row["chamfer_to_source_body"] = ch
                line += (f"; Chamfer to body {end} {ch['chamfer_target_to_recon'] * 1000:.1f} / "
                         f"{ch['chamfer_recon_to_target'] * 1000:.1f} mm")
        export_mesh_atomic(trimesh.Trimesh(v, f, process=False), out / f"{ply}_t{t:.2f}.ply")
        rows.append(row)
        bodies.append((v, f))
        seam_polys.append([poly for _, _, poly in polylines.values()])
        titles.append(title)
        print(f"  t={t:.2f}: {line}")
    failed = [row["t"] for row in rows if row["welded"] is None]
    report = {"a": a, "b": b, "root": str(root), "parts": list(spaces), "resolution": resolution,
              "not_welded_at": failed,
              "spaces": {n: str(s.folder) for n, s in spaces.items()}, "steps": rows}
    render_strip(out / "blend.png", bodies, seam_polys, titles,
                 f"bodies {a} → {b} part by part: codes and seams blended, {len(spaces)} part shape spaces, no refit")
    write_metrics_json(out / "report.json", report)
    print(f"  wrote {out / 'blend.png'}, {out / 'report.json'}")
    return report


if __name__ == "__main__":
    run_script(blend, sys.argv[1:], __doc__)
