"""A stitched body from its part reconstructions (issue 19): `python src/assemble.py runs=multirun/stitch_body/body0`.

Reads the part runs of one body (`python src/train.py -m --config-dir sweeps --config-name stitch_body data.body=0`:
a folder per part with config.yaml and surface/mesh.ply), takes each part's mesh back to the body's frame, zips
every part's rim onto the seam polylines it shares with its neighbours (the loops data_prep cut the parts along)
and writes the welded body beside the source body's same parts.

Options (key=value): runs (required: run folders or folders of them, comma-separated), out (<first runs
folder>/assembled), samples (100000: points per mesh for the body Chamfer).
Writes body.ply (the assembled body, source frame), body.png (front and side, the source body above),
report.json (the welded mesh's checks; per seam the gaps before welding beside the grid spacing and the normal
angles across it; the body Chamfer both ways; each part's own metrics).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the package lives beside this script

from deepcurrents.cli import parse_key_values, run_script

KEYS = {"runs": "text", "out": "text", "samples": "count"}
# Views of the body (elevation, azimuth): Anny faces −y, so azimuth −90° looks at its front, 0° at its left side.
BODY_VIEWS = ((0, -90), (0, 0))
# The assembled body has ~10⁵ faces: drawn whole (matplotlib takes a minute), not thinned to speckle.
BODY_RENDER_FACES = 400_000
ROW_NAMES = ("the source body's parts, welded", "assembled from the part reconstructions")


def parse(argv: list[str]) -> dict:
    return parse_key_values(argv, KEYS, ("runs",), "python src/assemble.py runs=multirun/stitch_body/body0 [out=...]")


def write_assembly(assembly, out: Path) -> dict:
    """body.ply, body.png and report.json under `out` (each written whole, then renamed into place)."""
    import trimesh

    from deepcurrents.render import render_comparison
    from deepcurrents.utils.atomic import export_mesh_atomic, write_metrics_json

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


def assemble(argv: list[str]) -> dict:
    args = parse(argv)
    from deepcurrents.stitching.assembly import assemble_body, find_part_runs

    paths = [Path(p) for p in args["runs"].split(",") if p]
    runs = find_part_runs(paths)
    out = Path(args.get("out") or paths[0] / "assembled")
    body = next(iter(runs.values())).body
    print(f"body {body}: {len(runs)} part runs ({', '.join(runs)}) -> {out}")
    assembly = assemble_body(runs, args.get("samples", 100_000))
    r = write_assembly(assembly, out)
    w, ch = r["welded"], r["body_chamfer"]
    print(f"  welded: {w['faces']} faces, watertight {w['watertight']}, manifold {w['edge_manifold']}, oriented "
          f"{w['winding_consistent']}, χ {w['euler_characteristic']}, border edges {w['border_edges']}")
    for seam, s in r["seams"].items():
        gaps = ", ".join(f"{p} {s['gap_before_welding'][p] * 1000:.2f} mm (grid {s['grid_spacing'][p] * 1000:.2f})"
                         for p in s["parts"])
        print(f"  {seam}: gap {gaps}; normal angle median {s['normal_angle']['median_deg']:.1f}°, "
              f"max {s['normal_angle']['max_deg']:.1f}° (source body {s['normal_angle_source_body']['median_deg']:.1f}°)")
    print(f"  body Chamfer: source→assembled {ch['chamfer_target_to_recon'] * 1000:.2f} mm, assembled→source "
          f"{ch['chamfer_recon_to_target'] * 1000:.2f} mm; wrote {out / 'body.ply'}, {out / 'body.png'}")
    return r


if __name__ == "__main__":
    run_script(assemble, sys.argv[1:], __doc__)
