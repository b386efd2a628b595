"""One seam of a stitched body edited in the body's frame, both its parts following it, and the body welded again.

The seam's loop (`geometry.loops.edit_loop`) is scaled, turned, tilted, shifted, or first taken part of the way to another
body's same seam. Each of its two parts gets the edited loop in its own frame and its target follows it by the
part's harmonic weights. The parts then come either from part runs, each refit from its weights on its deformed
target (a reconstruction's f_θ is not conditioned on Γ), or from part shape spaces decoded at the edited loops
(`stitching.space`, no refit). Written beside the welded body (`stitching.outputs`): the deformed targets, the
refit runs and a before/after picture around the seam.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import trimesh
from omegaconf import OmegaConf

from deepcurrents.data.prepared import PreparedCategory
from deepcurrents.data.reconstruction import TARGET_HALF_EXTENT
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.loops import LoopEdit, edit_loop, loop_frame
from deepcurrents.geometry.mesh_ops import compact
from deepcurrents.render import render_comparison
from deepcurrents.stitching.assembly import (
    BODY_EVAL_SAMPLES,
    AssemblyError,
    PartRun,
    assemble_body,
    find_part_runs,
    read_part_run,
)
from deepcurrents.stitching.edit import deformed_part, edited_part_loops, interpolate_loop
from deepcurrents.stitching.outputs import BODY_RENDER_FACES, write_assembly
from deepcurrents.stitching.seams import Seam, read_body_parts, seams_of, to_source_frame
from deepcurrents.stitching.space import DEFAULT_DECODE_RESOLUTION, check_body, decoded_runs, find_part_spaces
from deepcurrents.utils.atomic import export_mesh_atomic

DEFAULT_REFIT_SECONDS = 60.0
# The before/after picture shows the body within this many seam radii of the seam's centroid.
CROP_RADII = 5.0
# The assemblies whose body Chamfer is not reported (the unedited body, the control) only need their seam gaps and
# meshes: a token Chamfer sample.
GAPS_ONLY_SAMPLES = 1000
# The before/after picture's rows, for refit part runs (False) and decoded part shape spaces (True).
BEFORE_AFTER_ROW_NAMES = {False: ("before: the reconstructions", "after: the edited seam, both parts refit"),
                          True: ("before: decoded at the body's own loops",
                                 "after: decoded at the edited seam, no refit")}
# The refit of a run started without an exp= override: the part reconstruction's experiment.
DEFAULT_REFIT_EXP = "exp=stitch_part"


def describe(edit: dict) -> str:
    """The edit (`edit_seam`'s `edit`) in words, for the log line and the picture's caption."""
    towards = f"{edit['t']:g} of the way to body {edit['towards_body']}'s, " if edit["towards_body"] is not None else ""
    return (f"{towards}scale {edit['scale']:g}, turn {edit['turn_degrees']:g}°, tilt {edit['tilt_degrees']:g}°, "
            f"shift {edit['shift']}")


def refit(run: PartRun, target_ply: Path, out: Path, seconds: float, train_script: Path):
    """Start `train_script` (src/train.py) refitting `run`'s part on `target_ply` from its weights, for `seconds`,
    into `out`, its log beside it as <out>.log. Returns (the Popen, the open log); one thread each, so that the
    parts' refits run side by side."""
    overrides = [str(o) for o in OmegaConf.load(run.folder / ".hydra" / "overrides.yaml")] \
        if (run.folder / ".hydra" / "overrides.yaml").is_file() else []
    exp = [o for o in overrides if o.split("=")[0].lstrip("+") == "exp"] or [DEFAULT_REFIT_EXP]
    cmd = [sys.executable, str(train_script), *exp, f"data.category={run.category}", f"data.body={run.body}",
           f"data.root={run.root}", f"data.mesh_path={target_ply}", f"init_from={run.folder / 'checkpoints' / 'last.ckpt'}",
           f"budget.train_seconds={seconds}", f"hydra.run.dir={out}", "num_threads=1", "logger=csv",
           "trainer.enable_progress_bar=false", f"task_name=edit_{run.category}"]
    log = open(out.parent / f"{out.name}.log", "w")  # noqa: SIM115 - closed by the caller once the run ends
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT), log


def other_body_seam(root: Path, body: int, seam: Seam, index: int) -> np.ndarray:
    """The same seam on body `index` of prepared `root`: its loop (n, 3) in the body frame, in part a's loop order;
    `body` is the one being edited."""
    count = len(PreparedCategory(root, seam.part_a))
    if index >= count or index == body:
        raise ConfigError(f"towards={index}: {root} has bodies 0..{count - 1}, and this is body {body}; "
                          "name another one")
    a = read_body_parts(root, index, [seam.part_a])[seam.part_a]
    return to_source_frame(a["vertices"][a["loops"][seam.loop_a]], a)


def refit_parts(runs: dict, targets: dict, out: Path, seconds: float, train_script: Path) -> dict:
    """Refit each part of `targets` ({part: deformed vertices (V, 3)}, written as out/target_<part>.ply) from its
    run's weights, side by side, into out/<part>; {part: the refit `PartRun`}."""
    jobs = {p: refit(runs[p], out / f"target_{p}.ply", out / p, seconds, train_script) for p in targets}
    failed = []
    for p, (proc, log) in jobs.items():
        proc.wait()
        log.close()
        if proc.returncode != 0:
            failed.append(f"{p} (exit {proc.returncode}, see {out / (p + '.log')})")
    if failed:
        raise AssemblyError("refit failed: " + ", ".join(failed))
    return {p: read_part_run(out / p) for p in targets}


def crop(vertices: np.ndarray, faces: np.ndarray, center: np.ndarray, radius: float) -> tuple:
    """The part of a mesh (vertices (V, 3), faces (F, 3)) within `radius` of `center` (3,): (vertices, faces) of
    the faces with every vertex inside."""
    inside = np.linalg.norm(vertices - center, axis=1) <= radius
    kept, used = compact(faces[inside[faces].all(1)])
    return vertices[used], kept


def edit_seam(seam: str, edit: dict, train_script: Path, runs: list | None = None, spaces: list | None = None,
              body: int = 0, resolution: int = DEFAULT_DECODE_RESOLUTION, seconds: float = DEFAULT_REFIT_SECONDS,
              out: Path | None = None, samples: int = BODY_EVAL_SAMPLES) -> dict:
    """Edit `seam` ("<part a>-<part b>") of a body, let both its parts follow and weld the body again.

    edit: {towards_body (another body's index or None), t (its share, or None), scale, turn_degrees, tilt_degrees,
    shift (3 numbers, body units)}. The parts are either `runs` (the body's part runs: run folders or folders of
    them), the edited two refit for `seconds` each by `train_script` (src/train.py), or `spaces` (the part shape
    spaces' folders), body `body` decoded on a `resolution`³ grid; give one of the two. out: where everything is
    written (default <first folder>/edit_<seam>, or <first folder>/edit_body<body>_<seam> for spaces), which must
    be new or empty; samples: points per mesh for the body Chamfer. `ConfigError` names a seam these parts do not
    share, an edit that moves a part out of its box, or an out= that holds files. Returns the edited body's report,
    its "edit" entry the seam's gaps before and after and each edited part's metrics before and after.
    """
    part_spaces = None
    if spaces is not None:  # the body is decoded once the edit and out= are known to be good
        paths = [Path(p) for p in spaces]
        part_spaces = find_part_spaces(paths)
        index = body
        check_body(part_spaces, index)
        root, names = next(iter(part_spaces.values())).root, list(part_spaces)
    else:
        paths = [Path(p) for p in runs]
        part_runs = find_part_runs(paths)
        any_run = next(iter(part_runs.values()))
        root, index, names = any_run.root, any_run.body, list(part_runs)
    parts = read_body_parts(root, index, names)
    _, seams = seams_of(parts)
    by_name = {f"{s.part_a}-{s.part_b}": s for s in seams}
    name = seam
    if name not in by_name:
        raise ConfigError(f"seam={name}: not a seam of these parts; seams: {', '.join(by_name)}")
    chosen = by_name[name]
    a = parts[chosen.part_a]
    before_poly = to_source_frame(a["vertices"][a["loops"][chosen.loop_a]], a)
    start = before_poly
    if edit["towards_body"] is not None:
        start = interpolate_loop(before_poly, other_body_seam(root, index, chosen, edit["towards_body"]), edit["t"])
    after_poly = edit_loop(start, LoopEdit(scale=edit["scale"], turn_deg=edit["turn_degrees"],
                                           tilt_deg=edit["tilt_degrees"], translate=tuple(edit["shift"])))
    loops = edited_part_loops(parts, chosen, after_poly)
    targets = {p: deformed_part(parts[p], loops[p]) for p in loops}
    for p, v in targets.items():  # a reconstruction's target box, or where a shape space's augmentation keeps meshes
        box = TARGET_HALF_EXTENT if part_spaces is None else float(part_spaces[p].cfg.data.max_extent)
        if np.abs(v).max() >= box:
            raise ConfigError(f"the edit moves {p} out of its box (|x| up to {np.abs(v).max():.3f}, the box ends at "
                              f"{box:g}): a smaller edit")
    out = Path(out or paths[0] / (f"edit_{name}" if part_spaces is None else f"edit_body{index}_{name}"))
    if out.exists() and any(out.iterdir()):
        raise ConfigError(f"out={out} exists and is not empty: give another out= (nothing is overwritten)")
    out.mkdir(parents=True, exist_ok=True)
    for p, v in targets.items():
        export_mesh_atomic(trimesh.Trimesh(v, parts[p]["faces"], process=False), out / f"target_{p}.ply")
    if part_spaces is None:
        print(f"seam {name}: {describe(edit)}; refitting {chosen.part_a} and {chosen.part_b} for {seconds:g} s each "
              f"-> {out}")
        edited_runs = {**part_runs, **refit_parts(part_runs, targets, out, seconds, train_script)}
    else:
        seconds = None
        print(f"decoding body {index} from {len(part_spaces)} part shape spaces at {resolution}³")
        part_runs = decoded_runs(part_spaces, index, resolution=resolution)
        print(f"seam {name}: {describe(edit)}; decoding {chosen.part_a} and {chosen.part_b} at the edited seam "
              f"-> {out}")
        edited_runs = {**part_runs, **decoded_runs({p: part_spaces[p] for p in targets}, index, loops, resolution)}
    after = assemble_body(edited_runs, samples, edits={name: after_poly}, targets=targets)
    before = assemble_body(part_runs, GAPS_ONLY_SAMPLES if part_spaces is None else samples)
    # the control: the unedited reconstructions against the edited loop (what moving α_Γ alone would leave)
    unmoved = assemble_body(part_runs, GAPS_ONLY_SAMPLES,
                            edits={name: after_poly}).report["seams"][name]["gap_before_welding"]
    gaps_after = after.report["seams"][name]["gap_before_welding"]
    gaps_before = before.report["seams"][name]["gap_before_welding"]
    row = {"seam": name, **edit, "refit_seconds": seconds,
           "parts_from": "shape spaces" if part_spaces else "refit runs",
           "boundary_gap_to_edited_loop": gaps_after, "boundary_gap_before_edit": gaps_before,
           "boundary_gap_to_edited_loop_without_refit": unmoved,
           "loop_moved_by": float(np.abs(after_poly - before_poly).max()),
           **({"body_chamfer_before_edit": before.report["body_chamfer"]} if part_spaces is not None else {}),
           "parts": {p: {"before": before.report["part_metrics"][p], "after": after.report["part_metrics"][p]}
                     for p in targets}}
    after.report["edit"] = row
    r = write_assembly(after, out)
    center, _ = loop_frame(before_poly)
    radius = CROP_RADII * float(np.linalg.norm(before_poly - center, axis=1).mean())
    caption = (f"seam {name}: {describe(edit)}; boundary gap to the edited loop "
               + ", ".join(f"{p} {g * 1000:.2f} mm" for p, g in gaps_after.items()))
    render_comparison(out / "before_after.png", crop(before.vertices, before.faces, center, radius),
                      crop(after.vertices, after.faces, center, radius), [before_poly], caption,
                      views=((0, -90), (0, 0), (25, -60)), size=4.0,
                      row_names=BEFORE_AFTER_ROW_NAMES[part_spaces is not None], max_faces=BODY_RENDER_FACES,
                      bottom_loops=[after_poly])
    print(f"  the loop moved by up to {row['loop_moved_by'] * 1000:.1f} mm; each part's border to the edited loop: "
          + ", ".join(f"{p} {g * 1000:.2f} mm (unedited part: {unmoved[p] * 1000:.2f} mm; before the edit, to the old "
                      f"loop: {gaps_before[p] * 1000:.2f} mm)" for p, g in gaps_after.items()))
    print(f"  welded: watertight {r['welded']['watertight']}, χ {r['welded']['euler_characteristic']}; wrote "
          f"{out / 'before_after.png'}, {out / 'body.ply'}")
    return r
