"""A stitched body from its part reconstructions: `python src/assemble.py runs=multirun/stitch_body/body0`.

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

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.rules import TEXT, Count

KEYS = {"runs": TEXT, "out": TEXT, "samples": Count(1)}


def parse(argv: list[str]) -> dict:
    return parse_key_values(argv, KEYS, ("runs",), "python src/assemble.py runs=multirun/stitch_body/body0 [out=...]")


def assemble(argv: list[str]) -> dict:
    args = parse(argv)  # the arguments first: a refused one costs no imports
    from deepcurrents.stitching.assembly import assemble_and_write

    return assemble_and_write([Path(p) for p in args.pop("runs").split(",") if p], **args)


if __name__ == "__main__":
    run_script(assemble, sys.argv[1:], __doc__)
