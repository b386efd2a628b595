"""A body assembled from part reconstructions: each part's extracted mesh taken back to the source body's frame,
zipped onto the seams it shares with its neighbours, and measured against the source body.

The parts come from runs of `exp=stitch_part` (one per part, `sweeps/stitch_body.yaml`), each a folder holding
config.yaml (which part of which prepared body it fits) and surface/mesh.ply (its reconstruction, in the part's
prepared frame). Distances here are in the source frame (Anny's metres), where every part has its own scale.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from deepcurrents.errors import DeepCurrentsError

# The weld, the seams, the measures and the renderer (torch, trimesh, matplotlib) are imported in the functions
# that use them: src/assemble.py reads and refuses its folders first, in under a second.

# Runs whose reconstruction is written here, relative to the run folder (evaluation/reconstruction.py).
PART_MESH = Path("surface") / "mesh.ply"
PART_METRICS = Path("surface") / "metrics.json"
# Around each seam point, the part normals averaged over faces within this many grid spacings (a rim face alone
# is a sliver cut by the boundary trim; its normal says little about the surface's tangent plane there).
NORMAL_RADIUS_CELLS = 2.0
# Points per mesh for the body Chamfer (as the part evaluations' eval.samples default).
BODY_EVAL_SAMPLES = 100_000
# The body F-score's threshold, in the body's units: 1 cm on Anny (metres).
BODY_FSCORE_TAU = 0.01


class AssemblyError(DeepCurrentsError, ValueError):
    """Part runs that cannot be assembled (no runs, a part twice, parts of different bodies, a failed run)."""


@dataclass
class PartRun:
    """One part's reconstruction run. vertices (V, 3) and faces (F, 3): its mesh in the part's prepared frame."""

    folder: Path
    category: str
    body: int
    root: Path
    vertices: np.ndarray
    faces: np.ndarray
    grid_spacing: float          # the extraction's grid spacing, prepared units
    metrics: dict = field(default_factory=dict)


def _is_run(folder: Path) -> bool:
    return (folder / "config.yaml").is_file()


def read_part_run(folder: Path) -> PartRun:
    """One run folder (config.yaml + surface/mesh.ply) as a `PartRun`; `AssemblyError` names what is missing."""
    import json

    import trimesh
    from omegaconf import OmegaConf

    folder = Path(folder)
    try:
        cfg = OmegaConf.load(folder / "config.yaml")
        data = cfg.data
        category, root = str(data.category), Path(str(data.root))
        body = int(data.get("body", data.index))
        bounds = [float(b) for b in data.mesh_bounds]
        resolution = int(cfg.mesh.resolution)
    except Exception as err:  # noqa: BLE001 - a config of another kind of run, or a broken file
        first = next((ln.strip() for ln in str(err).splitlines() if ln.strip()), type(err).__name__)
        raise AssemblyError(f"{folder / 'config.yaml'}: not the config of a body-part run ({first}; part runs "
                            "come from python src/train.py -m --config-dir sweeps --config-name stitch_body)") from None
    if not (folder / PART_MESH).is_file():
        raise AssemblyError(f"{folder}: no {PART_MESH} (the run did not finish, or extracted no surface); rerun it "
                            f"with data.category={category} data.body={body}")
    mesh = trimesh.load(folder / PART_MESH, process=False, force="mesh")
    metrics = {}
    if (folder / PART_METRICS).is_file():
        metrics = json.loads((folder / PART_METRICS).read_text())
    return PartRun(folder, category, body, root, np.asarray(mesh.vertices, dtype=np.float64),
                   np.asarray(mesh.faces, dtype=np.int64), (bounds[1] - bounds[0]) / (resolution - 1), metrics)


def read_parts(paths, what: str, make: str, read) -> dict:
    """{part: read(folder)}, by part name, for the run folders (with config.yaml) among `paths` or inside them (a
    multirun's sweep folder), one per part (`read(folder).category`). `AssemblyError` names a missing folder, a part twice, or says
    that no folder holds a run of `what` and how to `make` them."""
    folders = []
    for p in map(Path, paths):
        if p.is_file():
            raise AssemblyError(f"{p}: a file; give a run folder or a folder of runs ({what})")
        if not p.is_dir():
            raise AssemblyError(f"{p}: no such folder")
        folders += [p] if _is_run(p) else sorted(q for q in p.iterdir() if q.is_dir() and _is_run(q))
    if not folders:
        raise AssemblyError(f"no {what} (folders with config.yaml) in {', '.join(map(str, paths))}; make them "
                            f"with {make}")
    parts: dict = {}
    for folder in folders:
        run = read(folder)
        if run.category in parts:
            raise AssemblyError(f"two {what} of {run.category}: {parts[run.category].folder} and {folder}; pass one")
        parts[run.category] = run
    return dict(sorted(parts.items()))  # one order whatever order the folders came in: seams are named alike


def find_part_runs(paths) -> dict[str, PartRun]:
    """{part: its run} from run folders or folders of run folders (a multirun's sweep folder), for one body."""
    runs = read_parts(paths, "part runs", "python src/train.py -m --config-dir sweeps --config-name stitch_body "
                      "data.body=0", read_part_run)
    bodies = {(r.root.resolve(), r.body) for r in runs.values()}
    if len(bodies) > 1:
        raise AssemblyError("the runs fit parts of different bodies: " + ", ".join(
            f"{r.category} of body {r.body} in {r.root}" for r in runs.values()))
    return runs


@dataclass
class Assembly:
    """The assembled body and what was measured on it (distances in the source frame)."""

    vertices: np.ndarray                 # (V, 3) the welded body
    faces: np.ndarray                    # (F, 3)
    target: tuple                        # (vertices, faces) of the source body's same parts, welded
    seams: dict                          # {seam: (part a, part b, polyline (n, 3))}
    report: dict


def seam_normal_angles(parts: dict, seams: dict, radius: dict) -> dict:
    """Per seam, the angle (degrees) between the two parts' surface normals at each polyline vertex.

    parts: {name: (vertices, faces)} oriented alike; seams: {seam: (part a, part b, polyline (n, 3))};
    radius: {part: the neighbourhood radius}. A part's normal at a seam point is the area-weighted mean normal of
    its faces whose centroids lie within the part's radius of the point (the nearest face if none). 0° along a
    seam: the parts meet with one tangent plane; a crease shows as large angles.
    """
    from scipy.spatial import cKDTree

    from deepcurrents.geometry.mesh_ops import face_cross

    normals = {}
    for name, (v, f) in parts.items():
        cross = face_cross(v, f)  # (F, 3): normal × 2 area
        normals[name] = (cKDTree(v[f].mean(1)), cross)

    def normal_at(name, points):
        tree, cross = normals[name]
        out = np.empty((len(points), 3))
        for i, near in enumerate(tree.query_ball_point(points, radius[name])):
            near = near if near else [int(tree.query(points[i])[1])]
            out[i] = cross[near].sum(0)
        return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-300)

    angles = {}
    for seam, (pa, pb, poly) in seams.items():
        if pa in parts and pb in parts:
            cos = (normal_at(pa, poly) * normal_at(pb, poly)).sum(1)
            angles[seam] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return angles


def clean_part(vertices: np.ndarray, faces: np.ndarray, loops: list[np.ndarray]) -> tuple[tuple, dict]:
    """A part reconstruction ready to weld: its largest piece, oriented so that its rims run along its loops, with
    every border closed but its rims (the border that runs along each of its loops Γ_i, `nearest_border`).
    Returns ((vertices, faces), what was done)."""
    from deepcurrents.stitching.weld import along, border_loops, fill_holes, largest_component, nearest_border

    v, f, dropped = largest_component(vertices, faces)
    borders = border_loops(f)
    rims, follows = set(), 0.0
    for lp in loops:
        if borders:
            dists = [np.linalg.norm(v[b][:, None] - lp[None], axis=2) for b in borders]
            k = nearest_border(dists)
            rims.add(k)
            follows += along(v[borders[k]], lp, dists[k].argmin(1))
    flipped = follows < 0
    if flipped:  # ∂Σ = Γ: a part's rims run along its loops (as every prepared part's do); an extraction the other
        f = f[:, ::-1].copy()  # way round was oriented by a current too weak to tell (a short run): turn it over
    v, f, filled = fill_holes(v, f, rims)
    return (v, f), {"faces_dropped": int(dropped), "holes_filled": len(filled),
                    "largest_hole_vertices": int(max(filled, default=0)), "flipped_to_follow_loops": bool(flipped)}


def angle_summary(angles: np.ndarray) -> dict:
    """Median, 90th percentile and largest of a seam's angles (degrees)."""
    return {"median_deg": float(np.median(angles)), "p90_deg": float(np.percentile(angles, 90)),
            "max_deg": float(angles.max())}


def join_parts(parts: dict, loops: dict, seams: dict, spacing: dict):
    """Clean every part (`clean_part`), weld them along the seams and measure each seam before welding.

    parts: {part: (vertices, faces)} in the source frame; loops: {part: its loops (n_i, 3), source frame};
    seams: {seam: (part a, part b, polyline (n, 3))}; spacing: {part: its extraction's grid spacing, source units}.
    Returns (the `WeldedMesh`, {part: its cleaning}, {seam: its parts, gaps before welding beside the grid
    spacing, and the normal angles across it}).
    """
    from deepcurrents.stitching.weld import WeldError, weld_parts

    recon, cleaning = {}, {}
    for n, (v, f) in parts.items():
        recon[n], cleaning[n] = clean_part(v, f, loops[n])
    try:
        welded = weld_parts(recon, seams)
    except WeldError as err:
        raise AssemblyError(str(err)) from None
    angles = seam_normal_angles(recon, seams, {n: NORMAL_RADIUS_CELLS * s for n, s in spacing.items()})
    rows = {}
    for seam, (pa, pb, poly) in seams.items():
        gaps = welded.seam_gaps[seam]
        rows[seam] = {
            "parts": [pa, pb], "vertices": len(poly),
            "gap_before_welding": {p: gaps[p] for p in (pa, pb)},
            "grid_spacing": {p: spacing[p] for p in (pa, pb)},
            "gap_within_grid_spacing": bool(all(gaps[p] <= spacing[p] for p in (pa, pb))),
            "normal_angle": angle_summary(angles[seam]),
        }
    return welded, cleaning, rows


def assemble_body(runs: dict[str, PartRun], eval_samples: int = BODY_EVAL_SAMPLES, edits: dict | None = None,
                  targets: dict | None = None) -> Assembly:
    """Weld the part reconstructions of one body along the seams their parts share, and measure the result.

    edits: {seam name: its edited polyline (n, 3), body frame} (`deepcurrents.stitching.edit`); targets: {part:
    vertices (V, 3) of its target in its prepared frame} replacing the prepared part (an edited body's deformed
    parts), for the source body the reconstruction is measured against.

    Report: per seam, each part's gap to the seam before welding (Hausdorff, source units) beside that part's grid
    spacing (source units), and the normal angles across it for the reconstruction and for the source body; the
    welded mesh's checks (`mesh_report`); the body Chamfer to the source body's same parts, both directions; per
    part, its run's own metrics (prepared units, as its surface/metrics.json) and its scale.
    """
    from deepcurrents.geometry.mesh_ops import mesh_area
    from deepcurrents.mesh_comparison import compare_meshes
    from deepcurrents.stitching.seams import (
        BODY_PARTS,
        SeamError,
        body_in_source_frame,
        read_body_parts,
        to_source_frame,
    )
    from deepcurrents.stitching.weld import WeldError, mesh_report, weld_parts

    any_run = next(iter(runs.values()))
    root, body = any_run.root, any_run.body
    names = list(runs)
    try:
        arrays = read_body_parts(root, body, names)
        target_parts, _, seams = body_in_source_frame(arrays)
        for seam, poly in (edits or {}).items():
            if seam not in seams:
                raise AssemblyError(f"no seam {seam!r} among these parts; seams: {', '.join(seams)}")
            seams[seam] = (seams[seam][0], seams[seam][1], np.asarray(poly, dtype=np.float64))
        for part, v in (targets or {}).items():
            target_parts[part] = (to_source_frame(v, arrays[part]), target_parts[part][1])
    except (OSError, KeyError, IndexError) as err:
        raise AssemblyError(f"{root}: cannot read body {body} of {', '.join(names)} ({err}); prepare it with "
                            "python -m data_prep --config-name body") from None
    except SeamError as err:
        raise AssemblyError(f"{root}: body {body}: {err}") from None
    recon, loops = {}, {}
    for n, r in runs.items():
        recon[n] = (to_source_frame(r.vertices, arrays[n]), r.faces)
        loops[n] = [to_source_frame(arrays[n]["vertices"][lp], arrays[n]) for lp in arrays[n]["loops"]]
    spacing = {n: r.grid_spacing / float(arrays[n]["scale"]) for n, r in runs.items()}
    welded, cleaning, seam_rows = join_parts(recon, loops, seams, spacing)
    try:
        target_welded = weld_parts(target_parts, seams)
        target = (target_welded.vertices, target_welded.faces)
    except WeldError as err:
        raise AssemblyError(str(err)) from None
    target_angles = seam_normal_angles(target_parts, seams, {n: NORMAL_RADIUS_CELLS * s for n, s in spacing.items()})
    for seam, row in seam_rows.items():
        row["normal_angle_source_body"] = angle_summary(target_angles[seam])
    welded_check = mesh_report(welded.vertices, welded.faces)
    report = {
        "body": body, "root": str(root), "parts": names,
        "missing_parts": [c for c in BODY_PARTS if c not in names and (root / c).is_dir()],
        "welded": welded_check, "source_body": mesh_report(*target),
        "body_chamfer": compare_meshes(target[0], target[1], welded.vertices, welded.faces, eval_samples,
                                       tau=BODY_FSCORE_TAU),
        "seams": seam_rows,
        "cleaning": cleaning,
        "genus": (2 - welded_check["euler_characteristic"]) // 2 if welded_check["watertight"] else None,
        "area": {"assembled": mesh_area(welded.vertices, welded.faces), "source_body": mesh_area(*target)},
        "part_metrics": {n: {"scale": float(arrays[n]["scale"]), "folder": str(r.folder),
                             **{k: r.metrics[k] for k in ("chamfer_target_to_recon", "chamfer_recon_to_target",
                                                          "boundary_error") if k in r.metrics}}
                         for n, r in runs.items()},
    }
    return Assembly(welded.vertices, welded.faces, target, seams, report)


def assemble_and_write(paths, out: Path | None = None, samples: int = BODY_EVAL_SAMPLES) -> dict:
    """The body of the part runs in `paths` (run folders or folders of them, `find_part_runs`) assembled, written
    under `out` (default <first folder>/assembled: `outputs.write_assembly`) and summarised on stdout; `samples`
    points per mesh for the body Chamfer. Returns the report."""
    paths = [Path(p) for p in paths]
    runs = find_part_runs(paths)
    out = Path(out or paths[0] / "assembled")
    body = next(iter(runs.values())).body
    print(f"body {body}: {len(runs)} part runs ({', '.join(runs)}) -> {out}")
    assembly = assemble_body(runs, samples)
    # imported once the folders are read: a refused folder costs no mesh library or renderer
    from deepcurrents.stitching.outputs import summary_lines, write_assembly

    r = write_assembly(assembly, out)
    for line in summary_lines(r, out):
        print(line)
    return r
