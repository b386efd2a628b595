"""What an assembled body leaves on disk and on stdout: body.ply (the welded body, source frame), body.png (front
and side, the source body's same parts above) and report.json; and the lines that summarise its report.
"""

from __future__ import annotations

from pathlib import Path

import trimesh

from deepcurrents.render import render_comparison
from deepcurrents.utils.atomic import export_mesh_atomic, write_metrics_json

# Views of the body (elevation, azimuth): Anny faces −y, so azimuth −90° looks at its front, 0° at its left side.
BODY_VIEWS = ((0, -90), (0, 0))
# The assembled body has ~10⁵ faces: drawn whole (matplotlib takes a minute), not thinned to speckle.
BODY_RENDER_FACES = 400_000
ROW_NAMES = ("the source body's parts, welded", "assembled from the part reconstructions")


def write_assembly(assembly, out: Path) -> dict:
    """body.ply, body.png and report.json of an `assembly.Assembly` under `out` (each written whole, then renamed
    into place). Returns its report."""
    out.mkdir(parents=True, exist_ok=True)
    r = assembly.report
    export_mesh_atomic(trimesh.Trimesh(assembly.vertices, assembly.faces, process=False), out / "body.ply")
    ch, w = r["body_chamfer"], r["welded"]
    caption = (f"body {r['body']}: {len(r['parts'])} parts, {len(r['seams'])} seams; "
               f"{'watertight' if w['watertight'] else 'not watertight'}, χ = {w['euler_characteristic']}\n"
               f"Chamfer source→assembled {ch['chamfer_target_to_recon'] * 1000:.1f} mm, "
               f"assembled→source {ch['chamfer_recon_to_target'] * 1000:.1f} mm")
    render_comparison(out / "body.png", assembly.target, (assembly.vertices, assembly.faces),
                      [poly for _, _, poly in assembly.seams.values()], caption, views=BODY_VIEWS, size=6.0,
                      max_faces=BODY_RENDER_FACES, row_names=ROW_NAMES, to_scale=True)
    write_metrics_json(out / "report.json", r)
    return r


def summary_lines(report: dict, out: Path) -> list[str]:
    """The log lines of an assembled body's report (`assembly.assemble_body`) written under `out`: the welded
    mesh's checks, each seam's gaps (mm, beside the grid spacing) and normal angles, and the body Chamfer."""
    w, ch = report["welded"], report["body_chamfer"]
    welded = (f"  welded: {w['faces']} faces, watertight {w['watertight']}, manifold {w['edge_manifold']}, oriented "
              f"{w['winding_consistent']}, χ {w['euler_characteristic']}, border edges {w['border_edges']}")
    lines = [welded]
    for seam, s in report["seams"].items():
        gaps = ", ".join(f"{p} {s['gap_before_welding'][p] * 1000:.2f} mm (grid {s['grid_spacing'][p] * 1000:.2f})"
                         for p in s["parts"])
        lines.append(f"  {seam}: gap {gaps}; normal angle median {s['normal_angle']['median_deg']:.1f}°, "
                     f"max {s['normal_angle']['max_deg']:.1f}° (source body "
                     f"{s['normal_angle_source_body']['median_deg']:.1f}°)")
    lines.append(f"  body Chamfer: source→assembled {ch['chamfer_target_to_recon'] * 1000:.2f} mm, assembled→source "
                 f"{ch['chamfer_recon_to_target'] * 1000:.2f} mm; wrote {out / 'body.ply'}, {out / 'body.png'}")
    return lines
