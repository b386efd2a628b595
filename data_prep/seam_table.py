"""The seam table of each body: which loop of which prepared part is which loop of which other part.

Every category of one source is cut from the same bodies (mesh i of each from body i) and keeps each vertex's
source index, so two loops are one seam when they pass through the same source vertices
(:func:`deepcurrents.stitching.seams.find_seams` checks that, the vertex correspondence, and that the two parts
run along the seam in opposite directions). One JSON per body, written atomically, under ``<out_dir>/seams/``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from data_prep.errors import DataPrepError

SEAMS_DIR = "seams"


def seam_table(root: Path, index: int, categories: list[str]) -> dict:
    """The seam table of body ``index``: {"body", "parts": {part: loop sizes}, "seams": [...], "open_loops": [...]}.

    Each seam: part_a, loop_a, part_b, loop_b (loop indices into each part's loop list), source_vertices (n,) in
    loop a's order, correspondence (n, 2) positions along loop a and loop b of each shared vertex, and
    length (the seam's length in the source frame: the body's own units)."""
    from deepcurrents.stitching.seams import SeamError, body_in_source_frame, read_body_parts
    from deepcurrents.stitching.weld import segment_lengths

    try:
        body = read_body_parts(root, index, categories)
        _, seams, polylines = body_in_source_frame(body)
    except SeamError as err:
        raise DataPrepError(str(root), f"body {index}: {err}") from None
    sizes = {c: [len(lp) for lp in body[c]["loops"]] for c in categories}
    paired = {(s.part_a, s.loop_a) for s in seams} | {(s.part_b, s.loop_b) for s in seams}
    rows = []
    for s in seams:
        poly = polylines[f"{s.part_a}-{s.part_b}"][2]
        rows.append({
            "name": f"{s.part_a}-{s.part_b}", "part_a": s.part_a, "loop_a": s.loop_a, "part_b": s.part_b,
            "loop_b": s.loop_b, "source_vertices": s.source_vertices.tolist(),
            "correspondence": s.correspondence.tolist(),
            "length": float(segment_lengths(poly).sum()),
        })
    return {
        "body": index,
        "parts": {c: list(sizes[c]) for c in categories},
        "seams": rows,
        "open_loops": [{"part": c, "loop": k} for c in categories for k in range(len(sizes[c]))
                       if (c, k) not in paired],
    }


def write_seam_tables(root: Path, categories: list[str], mesh_names: list[str]) -> Path:
    """One ``<root>/seams/<mesh name>.json`` per body (each written to a temporary file and renamed)."""
    out = Path(root) / SEAMS_DIR
    out.mkdir(parents=True, exist_ok=True)
    for i, name in enumerate(mesh_names):
        table = dict(seam_table(Path(root), i, categories), mesh=name)
        tmp = out / f".{name}.json.tmp-{os.getpid()}-{time.time_ns()}"
        tmp.write_text(json.dumps(table, indent=1))
        os.replace(tmp, out / f"{name}.json")
    return out
