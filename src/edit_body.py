"""Edit one seam of a stitched body and let it drive both parts:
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

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.rules import NON_NEGATIVE, POSITIVE, TEXT, Count, Numbers
from deepcurrents.config.settings import argument_rules

KEYS = {"runs": TEXT, "spaces": TEXT, "body": Count(0), **argument_rules(MeshSettings, "resolution"), "seam": TEXT,
        "scale": POSITIVE, "turn": Numbers(), "tilt": Numbers(), "shift": Numbers(), "towards": Count(0),
        "t": NON_NEGATIVE, "seconds": POSITIVE, "out": TEXT, "samples": Count(1)}
# The refit of part runs is a run of the training script beside this one.
TRAIN = Path(__file__).resolve().parent / "train.py"
# The options the package takes as given; the edit's own (scale, turn, tilt, shift, towards, t) parse() gathers
# into args["edit"].
PASSED = ("body", "resolution", "seconds", "out", "samples")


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


def edit_body(argv: list[str]) -> dict:
    args = parse(argv)  # the arguments first: a refused one costs no imports
    from deepcurrents.stitching.body_edit import edit_seam

    folders = {k: [Path(p) for p in args[k].split(",") if p] for k in ("runs", "spaces") if k in args}
    return edit_seam(args["seam"], args["edit"], TRAIN, **folders, **{k: args[k] for k in PASSED if k in args})


if __name__ == "__main__":
    run_script(edit_body, sys.argv[1:], __doc__)
