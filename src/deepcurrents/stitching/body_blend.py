"""Two bodies interpolated part by part through part shape spaces: at each t every part decoded from the blend of
its two codes at the blend of its two bodies' loops (`space.blended_body`), the parts welded along their shared
seams, a strip of the bodies drawn and every step measured. Nothing is refit.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import trimesh

from deepcurrents.errors import ConfigError
from deepcurrents.mesh_comparison import compare_meshes
from deepcurrents.render import draw_surface, save_figure
from deepcurrents.stitching.assembly import BODY_EVAL_SAMPLES, BODY_FSCORE_TAU, AssemblyError, join_parts
from deepcurrents.stitching.outputs import BODY_RENDER_FACES, BODY_VIEWS
from deepcurrents.stitching.seams import prepared_body
from deepcurrents.stitching.space import DEFAULT_DECODE_RESOLUTION, blended_body, check_body, find_part_spaces
from deepcurrents.stitching.weld import mesh_report, weld_parts
from deepcurrents.utils.atomic import export_mesh_atomic, write_metrics_json


def unwelded(parts: dict) -> tuple:
    """The parts {name: (vertices (V_i, 3), faces (F_i, 3))} as one mesh, side by side and not joined:
    (vertices (ΣV_i, 3), faces (ΣF_i, 3))."""
    offsets = np.cumsum([0] + [len(v) for v, _ in parts.values()])
    return (np.concatenate([v for v, _ in parts.values()]),
            np.concatenate([f + o for (_, f), o in zip(parts.values(), offsets)]))


def render_strip(path: Path, bodies: list, seams: list, titles: list[str], caption: str) -> Path:
    """One column per body ((vertices (V, 3), faces (F, 3)), with its seam polylines (n, 3) and title), one row per
    view (front and side, as an assembled body is drawn), every panel framed alike (the union of the bodies)."""
    allv = np.concatenate([v for v, _ in bodies])
    centre = 0.5 * (allv.min(0) + allv.max(0))
    lim = 0.5 * float((allv.max(0) - allv.min(0)).max()) * 1.05
    fig = plt.figure(figsize=(3.2 * len(bodies), 3.4 * len(BODY_VIEWS) + 0.6), dpi=110)
    for r, view in enumerate(BODY_VIEWS):
        for c, ((v, f), polys, title) in enumerate(zip(bodies, seams, titles)):
            ax = fig.add_subplot(len(BODY_VIEWS), len(bodies), r * len(bodies) + c + 1, projection="3d")
            draw_surface(ax, v - centre, f, [p - centre for p in polys], view, lim, title if r == 0 else None,
                         BODY_RENDER_FACES)
    return save_figure(fig, path, caption, 10)


def blend_bodies(spaces: list, steps: int, a: int = 0, b: int = 1, resolution: int = DEFAULT_DECODE_RESOLUTION,
                 out: Path | None = None, samples: int = BODY_EVAL_SAMPLES) -> dict:
    """Bodies `a` and `b` blended part by part through the part shape spaces in `spaces` (run folders or folders of
    them) at `steps` values of t from 0 to 1, each decoded on a `resolution`³ grid and welded.

    Writes under `out` (default <first folder>/blend_<a>_<b>, which must be new or empty) body_t<t>.ply for each
    welded t, parts_t<t>.ply (its parts as decoded) for a t whose parts cannot be welded, blend.png and
    report.json; at t = 0 and 1 the Chamfer to the source bodies (`samples` points per mesh). Returns the report.
    """
    paths = [Path(p) for p in spaces]
    part_spaces = find_part_spaces(paths)
    check_body(part_spaces, a, "a")
    check_body(part_spaces, b, "b")
    out = Path(out or paths[0] / f"blend_{a}_{b}")
    if out.exists() and any(out.iterdir()):
        raise ConfigError(f"out={out} exists and is not empty: give another out= (nothing is overwritten)")
    root = next(iter(part_spaces.values())).root
    sources = {}
    for end in (a, b):
        parts, _, polylines = prepared_body(root, end, list(part_spaces))
        if not polylines:
            raise ConfigError(f"the shape spaces of {', '.join(part_spaces)} (data under {root}) share no seam: "
                              "give the part shape spaces of one body's neighbouring parts (python src/train.py -m "
                              "--config-dir sweeps --config-name stitch_space)")
        welded = weld_parts(parts, polylines)
        sources[end] = (welded.vertices, welded.faces)
    print(f"bodies {a} and {b} blended part by part through {len(part_spaces)} part shape spaces, {steps} steps at "
          f"{resolution}³ -> {out}")
    out.mkdir(parents=True, exist_ok=True)
    rows, bodies, seam_polys, titles = [], [], [], []
    for t in np.linspace(0.0, 1.0, steps):
        t = float(t)
        parts, loops, polylines, spacing = blended_body(part_spaces, a, b, t, resolution)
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
                ch = compare_meshes(*sources[end], v, f, samples, tau=BODY_FSCORE_TAU)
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
    report = {"a": a, "b": b, "root": str(root), "parts": list(part_spaces), "resolution": resolution,
              "not_welded_at": failed,
              "spaces": {n: str(s.folder) for n, s in part_spaces.items()}, "steps": rows}
    render_strip(out / "blend.png", bodies, seam_polys, titles,
                 f"bodies {a} → {b} part by part: codes and seams blended, {len(part_spaces)} part shape spaces, "
                 "no refit")
    write_metrics_json(out / "report.json", report)
    print(f"  wrote {out / 'blend.png'}, {out / 'report.json'}")
    return report
