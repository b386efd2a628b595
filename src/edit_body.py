"""Edit one seam of a stitched body and let it drive both parts (issue 19):
`python src/edit_body.py runs=multirun/stitch_body/body0 seam=forearms_R-hands_R scale=1.3`.

The seam (a loop two parts share) is edited once in the body's frame: scaled about its centroid, turned about its
normal, tilted, shifted. Each of its two parts gets the edited loop in its own frame and loop order, and its target
follows it by the part's harmonic weights (the deformation the shape-space augmentation uses), so both targets end
exactly on the edited loop. Each part's current is then refit from its reconstruction's weights (`init_from`, the
same training as the part's run, for `seconds` of training), and the body is welded again with the edited seam.
A reconstruction's f_θ is not conditioned on Γ: moving Γ alone would leave the surface where it was, hence the refit.

With spaces= instead of runs= the parts are part shape spaces (`exp=stitch_space`, `sweeps/stitch_space.yaml`):
their encoders read the loops, so body `body` is decoded from its codes at the edited loops, with no refit
(`deepcurrents.stitching.space`).

Options (key=value): runs (the body's part runs, as for src/assemble.py) or spaces (the part shape spaces, a
folder of runs; then body (0) names the body and resolution (128) the decoding grid), seam (required: "<part a>-<part
b>", e.g. forearms_R-hands_R; a wrong name lists them), scale (1.0), turn (0: degrees about the seam's normal),
tilt (0: degrees), shift (0,0,0: body units, metres for Anny), towards (another body of the same prepared root: the
seam first takes a share t of the shape of that body's same seam, aligned rigidly onto this one), t (1.0, with
towards), seconds (60: refit training per part, runs= only), out (<first runs folder>/edit_<seam>, or <first spaces
folder>/edit_body<body>_<seam>), samples (100000: points per mesh for the body Chamfer).
Writes <out>/<part>/ (each refit run), target_<part>.ply (the deformed targets), before_after.png (the two parts
around the seam, before above after), body.ply and body.png (the edited body), report.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the package lives beside this script

from deepcurrents.cli import parse_key_values, run_script

KEYS = {"runs": "text", "spaces": "text", "body": "index", "resolution": "resolution", "seam": "text", "scale": "rate",
        "turn": "numbers", "tilt": "numbers", "shift": "numbers", "towards": "index", "t": "length", "seconds": "rate",
        "out": "text", "samples": "count"}
DEFAULT_REFIT_SECONDS = 60.0
# The before/after picture shows the body within this many seam radii of the seam's centroid.
CROP_RADII = 5.0
# The assemblies whose body Chamfer is not reported (the unedited body, the control) only need their seam gaps and
# meshes: a token Chamfer sample.
GAPS_ONLY_SAMPLES = 1000
ROW_NAMES = {False: ("before: the reconstructions", "after: the edited seam, both parts refit"),
             True: ("before: decoded at the body's own loops", "after: decoded at the edited seam, no refit")}
TRAIN = Path(__file__).resolve().parent / "train.py"


def parse(argv: list[str]) -> dict:
    from deepcurrents.errors import ConfigError

    args = parse_key_values(argv, KEYS, ("seam",),
                            "python src/edit_body.py runs=multirun/stitch_body/body0 seam=forearms_R-hands_R scale=1.3")
    if ("runs" in args) == ("spaces" in args):
        raise ConfigError("give runs=<part reconstructions> (refit after the edit) or spaces=<part shape spaces> "
                          "(decoded at the edited seam), one of the two")
    for key in ("body", "resolution"):
        if key in args and "spaces" not in args:
            raise ConfigError(f"{key}={args[key]}: only with spaces= (part runs fit one body at their own grid)")
    if "seconds" in args and "spaces" in args:
        raise ConfigError(f"seconds={args['seconds']:g}: a shape space is decoded at the edited seam, not refit")
    for key in ("turn", "tilt"):
        if key in args and len(args[key]) != 1:
            raise ConfigError(f"{key}={','.join(map(str, args[key]))}: one angle in degrees")
    if "shift" in args and len(args["shift"]) != 3:
        raise ConfigError(f"shift={','.join(map(str, args['shift']))}: three numbers x,y,z")
    if "t" in args and "towards" not in args:
        raise ConfigError(f"t={args['t']:g}: a share of the way towards another body; give towards=<body> too")
    args["edit"] = {"towards_body": args.get("towards"), "t": args.get("t", 1.0) if "towards" in args else None,
                    "scale": args.get("scale", 1.0), "turn_degrees": args.get("turn", [0.0])[0],
                    "tilt_degrees": args.get("tilt", [0.0])[0], "shift": args.get("shift", [0.0, 0.0, 0.0])}
    return args


def describe(edit: dict) -> str:
    """The edit in words, for the log line and the picture's caption."""
    towards = f"{edit['t']:g} of the way to body {edit['towards_body']}'s, " if edit["towards_body"] is not None else ""
    return (f"{towards}scale {edit['scale']:g}, turn {edit['turn_degrees']:g}°, tilt {edit['tilt_degrees']:g}°, "
            f"shift {edit['shift']}")


def refit(run, target_ply: Path, out: Path, seconds: float):
    """Start a refit run of `run`'s part on `target_ply` from its weights; returns the Popen (one thread each)."""
    import subprocess

    from omegaconf import OmegaConf

    overrides = [str(o) for o in OmegaConf.load(run.folder / ".hydra" / "overrides.yaml")] \
        if (run.folder / ".hydra" / "overrides.yaml").is_file() else []
    exp = [o for o in overrides if o.split("=")[0].lstrip("+") == "exp"] or ["exp=stitch_part"]
    cmd = [sys.executable, str(TRAIN), *exp, f"data.category={run.category}", f"data.body={run.body}",
           f"data.root={run.root}", f"data.mesh_path={target_ply}", f"init_from={run.folder / 'checkpoints' / 'last.ckpt'}",
           f"budget.train_seconds={seconds}", f"hydra.run.dir={out}", "num_threads=1", "logger=csv",
           "trainer.enable_progress_bar=false", f"task_name=edit_{run.category}"]
    log = open(out.parent / f"{out.name}.log", "w")  # noqa: SIM115 - closed by the caller once the run ends
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT), log


def other_body_seam(root, body: int, seam, index: int):
    """The same seam on body `index` of prepared `root` (body frame, in part a's loop order); `body` is the one
    being edited."""
    from deepcurrents.data.prepared import PreparedCategory
    from deepcurrents.errors import ConfigError
    from deepcurrents.stitching.seams import read_body_parts, to_source_frame

    count = len(PreparedCategory(root, seam.part_a))
    if index >= count or index == body:
        raise ConfigError(f"towards={index}: {root} has bodies 0..{count - 1}, and this is body {body}; "
                          "name another one")
    a = read_body_parts(root, index, [seam.part_a])[seam.part_a]
    return to_source_frame(a["vertices"][a["loops"][seam.loop_a]], a)


def refit_parts(runs: dict, targets: dict, out: Path, seconds: float) -> dict:
    """Refit each part of `targets` ({part: deformed vertices}, written as out/target_<part>.ply) from its run's
    weights, side by side; {part: the refit `PartRun`}."""
    from deepcurrents.stitching.assembly import AssemblyError, read_part_run

    jobs = {p: refit(runs[p], out / f"target_{p}.ply", out / p, seconds) for p in targets}
    failed = []
    for p, (proc, log) in jobs.items():
        proc.wait()
        log.close()
        if proc.returncode != 0:
            failed.append(f"{p} (exit {proc.returncode}, see {out / (p + '.log')})")
    if failed:
        raise AssemblyError("refit failed: " + ", ".join(failed))
    return {p: read_part_run(out / p) for p in targets}


def crop(vertices, faces, center, radius):
    """The part of a mesh within `radius` of `center`: (vertices, faces) of the faces with every vertex inside."""
    import numpy as np

    from deepcurrents.geometry.mesh_ops import compact

    inside = np.linalg.norm(vertices - center, axis=1) <= radius
    kept, used = compact(faces[inside[faces].all(1)])
    return vertices[used], kept


def edit_body(argv: list[str]) -> dict:
    args = parse(argv)  # the arguments first: a refused one costs no imports
    import numpy as np
    import trimesh

    from assemble import BODY_RENDER_FACES, write_assembly
    from deepcurrents.data.reconstruction import TARGET_HALF_EXTENT
    from deepcurrents.errors import ConfigError
    from deepcurrents.render import render_comparison
    from deepcurrents.stitching.assembly import assemble_body, find_part_runs
    from deepcurrents.stitching.edit import (
        deformed_part,
        edit_loop,
        edited_part_loops,
        interpolate_loop,
        loop_frame,
    )
    from deepcurrents.stitching.seams import read_body_parts, seams_of, to_source_frame
    from deepcurrents.stitching.space import (
        DEFAULT_DECODE_RESOLUTION,
        check_body,
        decoded_runs,
        find_part_spaces,
    )
    from deepcurrents.utils.atomic import export_mesh_atomic

    edit = args["edit"]
    spaces = None
    if "spaces" in args:  # the body is decoded once the edit and out= are known to be good
        paths = [Path(p) for p in args["spaces"].split(",") if p]
        spaces = find_part_spaces(paths)
        index = args.get("body", 0)
        check_body(spaces, index)
        root, names = next(iter(spaces.values())).root, list(spaces)
        resolution = args.get("resolution", DEFAULT_DECODE_RESOLUTION)
    else:
        paths = [Path(p) for p in args["runs"].split(",") if p]
        runs = find_part_runs(paths)
        any_run = next(iter(runs.values()))
        root, index, names = any_run.root, any_run.body, list(runs)
    body = read_body_parts(root, index, names)
    _, seams = seams_of(body)
    by_name = {f"{s.part_a}-{s.part_b}": s for s in seams}
    name = args["seam"]
    if name not in by_name:
        raise ConfigError(f"seam={name}: not a seam of these parts; seams: {', '.join(by_name)}")
    seam = by_name[name]
    a = body[seam.part_a]
    before_poly = to_source_frame(a["vertices"][a["loops"][seam.loop_a]], a)
    start = before_poly
    if edit["towards_body"] is not None:
        start = interpolate_loop(before_poly, other_body_seam(root, index, seam, edit["towards_body"]), edit["t"])
    after_poly = edit_loop(start, edit["scale"], edit["turn_degrees"], edit["tilt_degrees"], edit["shift"])
    loops = edited_part_loops(body, seam, after_poly)
    targets = {p: deformed_part(body[p], loops[p]) for p in loops}
    for p, v in targets.items():  # a reconstruction's target box, or where a shape space's augmentation keeps meshes
        box = TARGET_HALF_EXTENT if spaces is None else float(spaces[p].cfg.data.max_extent)
        if np.abs(v).max() >= box:
            raise ConfigError(f"the edit moves {p} out of its box (|x| up to {np.abs(v).max():.3f}, the box ends at "
                              f"{box:g}): a smaller edit")
    out = Path(args.get("out") or paths[0] / (f"edit_{name}" if spaces is None else f"edit_body{index}_{name}"))
    if out.exists() and any(out.iterdir()):
        raise ConfigError(f"out={out} exists and is not empty: give another out= (nothing is overwritten)")
    out.mkdir(parents=True, exist_ok=True)
    for p, v in targets.items():
        export_mesh_atomic(trimesh.Trimesh(v, body[p]["faces"], process=False), out / f"target_{p}.ply")
    if spaces is None:
        seconds = args.get("seconds", DEFAULT_REFIT_SECONDS)
        print(f"seam {name}: {describe(edit)}; refitting {seam.part_a} and {seam.part_b} for {seconds:g} s each -> {out}")
        edited_runs = {**runs, **refit_parts(runs, targets, out, seconds)}
    else:
        seconds = None
        print(f"decoding body {index} from {len(spaces)} part shape spaces at {resolution}³")
        runs = decoded_runs(spaces, index, resolution=resolution)
        print(f"seam {name}: {describe(edit)}; decoding {seam.part_a} and {seam.part_b} at the edited seam -> {out}")
        edited_runs = {**runs, **decoded_runs({p: spaces[p] for p in targets}, index, loops, resolution)}
    after = assemble_body(edited_runs, args.get("samples", 100_000), edits={name: after_poly}, targets=targets)
    before = assemble_body(runs, GAPS_ONLY_SAMPLES if spaces is None else args.get("samples", 100_000))
    # the control: the unedited reconstructions against the edited loop (what moving α_Γ alone would leave)
    unmoved = assemble_body(runs, GAPS_ONLY_SAMPLES, edits={name: after_poly}).report["seams"][name]["gap_before_welding"]
    gaps_after = after.report["seams"][name]["gap_before_welding"]
    gaps_before = before.report["seams"][name]["gap_before_welding"]
    edit = {"seam": name, **edit, "refit_seconds": seconds, "parts_from": "shape spaces" if spaces else "refit runs",
            "boundary_gap_to_edited_loop": gaps_after, "boundary_gap_before_edit": gaps_before,
            "boundary_gap_to_edited_loop_without_refit": unmoved,
            "loop_moved_by": float(np.abs(after_poly - before_poly).max()),
            **({"body_chamfer_before_edit": before.report["body_chamfer"]} if spaces is not None else {}),
            "parts": {p: {"before": before.report["part_metrics"][p], "after": after.report["part_metrics"][p]}
                      for p in targets}}
    after.report["edit"] = edit
    r = write_assembly(after, out)
    center, _ = loop_frame(before_poly)
    radius = CROP_RADII * float(np.linalg.norm(before_poly - center, axis=1).mean())
    caption = (f"seam {name}: {describe(args['edit'])}; boundary gap to the edited loop "
               + ", ".join(f"{p} {g * 1000:.2f} mm" for p, g in gaps_after.items()))
    render_comparison(out / "before_after.png", crop(before.vertices, before.faces, center, radius),
                      crop(after.vertices, after.faces, center, radius), [before_poly], caption,
                      views=((0, -90), (0, 0), (25, -60)), size=4.0, row_names=ROW_NAMES[spaces is not None],
                      max_faces=BODY_RENDER_FACES,
                      bottom_loops=[after_poly])
    print(f"  the loop moved by up to {edit['loop_moved_by'] * 1000:.1f} mm; each part's border to the edited loop: "
          + ", ".join(f"{p} {g * 1000:.2f} mm (unedited part: {unmoved[p] * 1000:.2f} mm; before the edit, to the old loop: "
                      f"{gaps_before[p] * 1000:.2f} mm)" for p, g in gaps_after.items()))
    print(f"  welded: watertight {r['welded']['watertight']}, χ {r['welded']['euler_characteristic']}; wrote "
          f"{out / 'before_after.png'}, {out / 'body.ply'}")
    return r


if __name__ == "__main__":
    run_script(edit_body, sys.argv[1:], __doc__)
