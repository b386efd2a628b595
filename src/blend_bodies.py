"""Two bodies interpolated part by part through a stitched shape space:
`python src/blend_bodies.py spaces=multirun/stitch_space a=0 b=1`.

The part shape spaces (`python src/train.py -m --config-dir sweeps --config-name stitch_space`) each have a code
per body and read their part's loops. At each t of `bodies` values from 0 to 1 every part is decoded from the blend
(1 − t) z_a + t z_b of its two codes at the blend of its two bodies' loops (vertex by vertex, in the source frame,
so pose blends too), in its frame blended alike; the parts that share a seam read one blended curve, and are
welded along it (`deepcurrents.stitching.space`). Nothing is refit.

Options (key=value): spaces (required: the part shape spaces, a sweep folder or run folders, comma-separated),
a (0), b (1): the two bodies, bodies (5: values of t, both ends included), resolution (128: the decoding grid per
axis), out (<first spaces folder>/blend_<a>_<b>), samples (100000: points per mesh for the end bodies' Chamfer).
Writes blend.png (one column per t, front above side), body_t<t>.ply for every t and report.json: per t the
welded mesh's checks and per seam the gaps before welding beside the grid spacing and the normal angles; at
t = 0 and 1 the Chamfer to the source bodies a and b. A t whose parts cannot be welded (a part decoded too coarsely,
e.g. two of its openings run together) is said in the report and the log, its parts written unwelded as
parts_t<t>.ply and drawn as decoded; the other steps go on.
"""

import sys
from pathlib import Path

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.rules import TEXT, Count
from deepcurrents.config.settings import argument_rules

KEYS = {"spaces": TEXT, "a": Count(0), "b": Count(0), "bodies": Count(1), **argument_rules(MeshSettings, "resolution"),
        "out": TEXT, "samples": Count(1)}
DEFAULT_STEPS = 5


def parse(argv: list[str]) -> dict:
    from deepcurrents.errors import ConfigError

    args = parse_key_values(argv, KEYS, ("spaces",), "python src/blend_bodies.py spaces=multirun/stitch_space a=0 b=1")
    if args.get("a", 0) == args.get("b", 1):
        raise ConfigError(f"a={args.get('a', 0)} and b={args.get('b', 1)}: blend two different bodies")
    if args.get("bodies", DEFAULT_STEPS) < 2:
        raise ConfigError(f"bodies={args['bodies']}: at least 2 (both ends)")
    return args


def blend(argv: list[str]) -> dict:
    args = parse(argv)  # the arguments first: a refused one costs no imports
    from deepcurrents.stitching.body_blend import blend_bodies

    spaces = [Path(p) for p in args.pop("spaces").split(",") if p]
    return blend_bodies(spaces, steps=args.pop("bodies", DEFAULT_STEPS), **args)


if __name__ == "__main__":
    run_script(blend, sys.argv[1:], __doc__)
