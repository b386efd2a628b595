"""The seam table of a body cut into parts: which boundary loop of which part is which loop of which other part.

Parts cut from one source mesh keep, for every vertex, its index in the source (`source_vertex_index` of a
prepared category). Two loops are one seam when they pass through the same source vertices; their faces then lie
on either side of it, so a consistently oriented whole has them run along the seam in opposite directions (each
loop runs like the directed edges of its own part's faces).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deepcurrents.data.prepared import PreparedCategory, split_loops
from deepcurrents.errors import DeepCurrentsError


class SeamError(DeepCurrentsError, ValueError):
    """Parts whose loops cannot form seams (a loop shared by three parts, a partial overlap, equal directions)."""


@dataclass(frozen=True)
class Seam:
    """One loop shared by two parts.

    part_a, loop_a, part_b, loop_b: the parts and the index of the loop in each part's loop list.
    correspondence: (n, 2) positions along loop a and loop b of the same source vertex, in loop a's order.
    source_vertices: (n,) the shared source vertices, in loop a's order.
    """

    part_a: str
    loop_a: int
    part_b: str
    loop_b: int
    correspondence: np.ndarray
    source_vertices: np.ndarray


def _cyclic_direction(a: np.ndarray, pos_b: dict[int, int]) -> int:
    """+1 if cycle b visits the shared vertices in a's cyclic order, −1 if in reverse (both the same vertex set;
    pos_b: each vertex's position along b)."""
    n = len(pos_b)
    steps = [(pos_b[int(a[(i + 1) % len(a)])] - pos_b[int(a[i])]) % n for i in range(len(a))]
    if all(s == 1 for s in steps):
        return 1
    if all(s == n - 1 for s in steps):
        return -1
    raise SeamError("two loops share their vertices but not their order along the loop (not one seam)")


def find_seams(loops: dict[str, list[np.ndarray]]) -> list[Seam]:
    """The seams among parts.

    Args:
        loops: {part name: its boundary loops}, each loop the source-vertex indices (n_i,) of its vertices in the
            order the part's faces traverse its border.
    Returns:
        one `Seam` per loop shared by two parts (parts in the order given, then loops), each checked to be
        traversed in opposite directions; loops of no other part (open ends, e.g. a wrist cut with no hand) are
        not seams. Raises `SeamError` for a loop in three parts, two loops that overlap without being equal, or a
        seam both parts run along in the same direction.
    """
    owners: dict[frozenset, list[tuple[str, int, np.ndarray]]] = {}
    loop_of_vertex: dict[int, frozenset] = {}
    for part, part_loops in loops.items():
        for k, lp in enumerate(part_loops):
            lp = np.asarray(lp, dtype=np.int64)
            key = frozenset(lp.tolist())
            if len(key) != len(lp):
                raise SeamError(f"{part} loop {k} passes through a source vertex twice")
            owners.setdefault(key, []).append((part, k, lp))
            for v in lp.tolist():
                if loop_of_vertex.setdefault(v, key) != key:
                    p0, k0, _ = owners[loop_of_vertex[v]][0]
                    raise SeamError(f"{part} loop {k} and {p0} loop {k0} share source vertex {v} but are not the "
                                    "same loop")
    seams = []
    for entries in owners.values():
        if len(entries) == 1:
            continue
        if len(entries) > 2:
            raise SeamError("a loop shared by more than two parts: " + ", ".join(f"{p} loop {k}" for p, k, _ in entries))
        (pa, ka, a), (pb, kb, b) = entries
        if pa == pb:
            raise SeamError(f"{pa} has two loops through the same source vertices ({ka} and {kb})")
        pos_b = {int(v): i for i, v in enumerate(b)}
        if _cyclic_direction(a, pos_b) != -1:
            raise SeamError(f"{pa} loop {ka} and {pb} loop {kb} run along their seam in the same direction: the parts "
                            "are not consistently oriented (one would be inside out)")
        corr = np.array([[i, pos_b[int(v)]] for i, v in enumerate(a)], dtype=np.int64)
        seams.append(Seam(pa, ka, pb, kb, corr, a.copy()))
    return seams


# The body parts data_prep cuts by default (one side: the right arm), in the order their seams chain.
PREPARED_PARTS = ("hands", "forearms", "arms", "torsos", "heads")
# Every part of a whole body (python -m data_prep --config-name body -> data/body): both sides, legs included.
BODY_PARTS = ("heads", "torsos", *(f"{part}_{side}" for part in ("arms", "forearms", "hands", "thighs", "shins", "feet")
                                  for side in "RL"))


def read_body_parts(root, index: int, categories) -> dict[str, dict]:
    """Mesh `index` of each prepared category: its npz arrays (the source-vertex index and the frame too, which
    the category's items leave out) and its loops, each read once."""

    out = {}
    for cat in categories:
        prepared = PreparedCategory(root, cat)
        with np.load(prepared.folder / f"{prepared.names[index]}.npz") as z:
            arrays = {k: np.asarray(z[k]) for k in ("vertices", "faces", "loop_vertices", "loop_offsets",
                                                     "source_vertex_index", "scale", "rotation", "center",
                                                     "harmonic_weights")}
        arrays["loops"] = split_loops(arrays["loop_vertices"], arrays["loop_offsets"])
        out[cat] = arrays
    return out


def body_seams(root, index: int, categories=PREPARED_PARTS) -> tuple[dict[str, list[np.ndarray]], list[Seam]]:
    """The seam table of body `index` of the prepared categories under `root` (every category is cut from the
    same source bodies, mesh i of each from body i): ({category: its loops as source-vertex indices}, seams)."""
    return seams_of(read_body_parts(root, index, categories))


def seams_of(body: dict[str, dict]) -> tuple[dict[str, list[np.ndarray]], list[Seam]]:
    """`body_seams` of parts already read (`read_body_parts`)."""
    loops = {cat: [a["source_vertex_index"][lp] for lp in a["loops"]] for cat, a in body.items()}
    return loops, find_seams(loops)


def prepared_body(root, index: int, categories=PREPARED_PARTS):
    """Body `index` of the prepared categories in its source frame: (parts {category: (vertices (V, 3) float64,
    faces (F, 3))}, seams, {seam name "<a>-<b>": (part a, part b, polyline (n, 3) of the shared loop in part a's
    order)}). A prepared mesh is scale · (source − center) @ rotationᵀ; this undoes it."""
    return body_in_source_frame(read_body_parts(root, index, categories))


def body_in_source_frame(body: dict[str, dict]):
    """`prepared_body` of parts already read (`read_body_parts`)."""
    _, seams = seams_of(body)
    parts = {cat: (to_source_frame(a["vertices"], a), a["faces"].astype(np.int64)) for cat, a in body.items()}
    polylines = {f"{s.part_a}-{s.part_b}": (s.part_a, s.part_b, parts[s.part_a][0][body[s.part_a]["loops"][s.loop_a]])
                 for s in seams}
    return parts, seams, polylines


def to_source_frame(vertices: np.ndarray, part: dict) -> np.ndarray:
    """Points (n, 3) of a part's prepared frame (its box) in the source body's frame: the inverse of
    prepared = scale · (source − center) @ rotationᵀ, with `part` the arrays `read_body_parts` gives."""
    return np.asarray(vertices, dtype=np.float64) / float(part["scale"]) @ np.asarray(part["rotation"]) + part["center"]


def to_prepared_frame(points: np.ndarray, part: dict) -> np.ndarray:
    """Points (n, 3) of the source frame in a part's prepared frame (the inverse of `to_source_frame`)."""
    return float(part["scale"]) * (np.asarray(points, dtype=np.float64) - part["center"]) @ np.asarray(part["rotation"]).T
