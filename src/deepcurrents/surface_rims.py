"""Whether an extracted surface is a sheet that spans its loops: a rim on every loop of Γ, no closed piece.

A current ∇f + α_Γ represents a surface with boundary Γ; its extraction is right only where the mesh's border
runs along every loop. Two failures leave no trace in the distances a user looks at first:
- **a loop without a rim**: the level set passes over the loop without ending on it (a reconstruction that turns
  in at a head's neck and closes inside the skull, a shape-space decode that caps a wrist);
- **a closed piece**: a connected piece of the mesh without any border (a bubble inside a closed part, or the
  whole surface closed over its loops).

`check_rims` measures both on a mesh (vertices (V, 3), faces (F, 3)) and its loops; `RimReport.metrics` gives the
numbers every evaluation writes to metrics.json, and `rim_warnings` the one-line warnings read back from them;
`rim_metrics` does both for an evaluator (the lines logged and kept under ``surface_warnings``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import torch

from deepcurrents.geometry.mesh_ops import face_areas, face_components
from deepcurrents.geometry.polyline_distance import closest_point_on_segments

log = logging.getLogger(__name__)

# The border counts as on a loop within this many marching-cubes cells of it: the trimmed rim lies within a
# fraction of a cell of Γ, and the paper's untrimmed rim about 3 cells outside it on the disk at 128³.
RIM_TOLERANCE_CELLS = 4.0
# A loop has its rim when the border runs within the tolerance over at least this share of the loop's length
# (a sound extraction covers all of it; a level set that closes over part of a loop leaves a gap).
RIM_MIN_COVERAGE = 0.9
# Sample points along each loop per tolerance length: the coverage is a length share to about 1/(4 × samples).
LOOP_SAMPLES_PER_TOLERANCE = 4
# ... and at least this many on a loop shorter than a few tolerances.
MIN_LOOP_SAMPLES = 32


@dataclass(frozen=True)
class RimReport:
    """coverage: per loop, the share of its length within the tolerance of the mesh's border; pieces: the mesh's
    connected pieces (through shared edges); closed_pieces: those without a border edge; closed_area_share: their
    share of the mesh's area (0 for an empty mesh)."""

    coverage: tuple[float, ...]
    pieces: int
    closed_pieces: int
    closed_area_share: float

    @property
    def loops_without_rim(self) -> tuple[int, ...]:
        """Indices of the loops whose coverage is under `RIM_MIN_COVERAGE`."""
        return tuple(i for i, c in enumerate(self.coverage) if c < RIM_MIN_COVERAGE)

    def metrics(self) -> dict:
        """The report as numbers (metrics.json, loggers): per-loop coverage as ``rim_coverage_loop<i>``."""
        out = {"loops_without_rim": len(self.loops_without_rim),
               "rim_coverage_min": min(self.coverage, default=1.0),
               "closed_pieces": self.closed_pieces, "closed_area_share": self.closed_area_share}
        out.update({f"rim_coverage_loop{i}": c for i, c in enumerate(self.coverage)})
        return out


def closed_polyline_segments(points: np.ndarray) -> np.ndarray:
    """The segments (n, 2, 3) of a closed polygon through points (n, 3) (the last point joined to the first)."""
    p = np.asarray(points, np.float64)
    return np.stack([p, np.roll(p, -1, axis=0)], axis=1)


def _border_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges used by exactly one face: (E, 2) vertex pairs and (E,) the face of each."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    owner = np.tile(np.arange(len(faces)), 3)
    _, inverse, counts = np.unique(np.sort(edges, axis=1), axis=0, return_inverse=True, return_counts=True)
    once = counts[inverse.reshape(-1)] == 1
    return edges[once], owner[once]


def _coverage(loop: np.ndarray, border: np.ndarray, tolerance: float) -> float:
    """Share of the closed polygon `loop` (n, 3) within `tolerance` of the border segments (E, 2, 3), from points
    spaced evenly by arc length, `LOOP_SAMPLES_PER_TOLERANCE` per tolerance (at least `MIN_LOOP_SAMPLES`): the
    count follows the loop's length, not its vertex count (a loop of millions of vertices costs the same)."""
    if len(border) == 0:
        return 0.0
    seg = closed_polyline_segments(loop)
    lengths = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    ends = np.cumsum(lengths)
    total = float(ends[-1])
    if total == 0:
        return 0.0
    m = max(MIN_LOOP_SAMPLES, int(np.ceil(total * LOOP_SAMPLES_PER_TOLERANCE / tolerance)))
    at = (np.arange(m) + 0.5) * (total / m)  # midpoints of m equal arcs
    k = np.minimum(np.searchsorted(ends, at, side="right"), len(seg) - 1)  # the segment holding each point
    t = (at - (ends[k] - lengths[k])) / np.maximum(lengths[k], 1e-300)
    pts = seg[k, 0] + np.clip(t, 0, 1)[:, None] * (seg[k, 1] - seg[k, 0])
    dist, _, _ = closest_point_on_segments(torch.from_numpy(pts), torch.from_numpy(border))
    return float((dist.numpy() <= tolerance).mean())


def check_rims(vertices: np.ndarray, faces: np.ndarray, loops: list[np.ndarray], cell: float) -> RimReport:
    """Rims and closed pieces of a mesh (vertices (V, 3), faces (F, 3)) extracted on a grid of spacing `cell`,
    for the loops of Γ (each (n_i, 3), a closed polygon). Vertices must be shared between faces (marching
    cubes' and `clip_mesh`'s are), else every face is a piece of its own."""
    if not cell > 0:
        raise ValueError(f"cell must be positive, got {cell!r}")
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    tolerance = RIM_TOLERANCE_CELLS * cell
    if len(f) == 0:
        return RimReport(tuple(0.0 for _ in loops), 0, 0, 0.0)
    edges, owner = _border_edges(f)
    border = v[edges]
    coverage = tuple(_coverage(lp, border, tolerance) for lp in loops)
    label = face_components(f)
    pieces = int(label.max()) + 1
    closed = np.setdiff1d(np.arange(pieces), label[owner])
    area = face_areas(v, f)
    total = float(area.sum())
    share = float(area[np.isin(label, closed)].sum() / total) if total > 0 else 0.0
    return RimReport(coverage, pieces, len(closed), share)


def rim_warnings(metrics: dict, what: str = "the surface") -> list[str]:
    """One line per problem that `RimReport.metrics` (inside `metrics`) records: loops without a rim, named by
    index, and closed pieces; [] for a sound surface or metrics without the report."""
    lines = []
    loops = sorted((int(k.removeprefix("rim_coverage_loop")), c) for k, c in metrics.items()
                   if k.startswith("rim_coverage_loop") and isinstance(c, (int, float)))
    bare = [(i, c) for i, c in loops if c < RIM_MIN_COVERAGE]
    if bare:
        named = ", ".join(f"loop {i} ({100 * c:.0f}% of it)" for i, c in bare)
        lines.append(f"{what} has no rim on {named}: its border does not follow the loop, so the level set "
                     "passes over it (closed over or turned inside); look at the mesh before using it")
    n = metrics.get("closed_pieces", 0)
    if n:
        lines.append(f"{what} has {n} closed piece(s) without a border, {100 * metrics['closed_area_share']:.1f}% "
                     "of its area: the level set closed on itself (a bubble, or a sheet folded back inside)")
    return lines


def rim_metrics(vertices: np.ndarray, faces: np.ndarray, loops: list[np.ndarray], cell: float,
                what: str = "the surface") -> dict:
    """`check_rims`' metrics of an extracted mesh and, under ``surface_warnings``, its `rim_warnings` (a list of
    lines, each also logged as a warning): what an evaluator adds to its metrics."""
    metrics = check_rims(vertices, faces, loops, cell).metrics()
    lines = rim_warnings(metrics, what)
    for line in lines:
        log.warning(line)
    return {**metrics, "surface_warnings": lines}


def rim_caption(metrics: dict) -> str:
    """A short caption suffix naming what `rim_warnings` warns of ("" for a sound surface): pictures say it too."""
    bare = [k.removeprefix("rim_coverage_loop") for k, c in metrics.items()
            if k.startswith("rim_coverage_loop") and isinstance(c, (int, float)) and c < RIM_MIN_COVERAGE]
    parts = [f"NO RIM on loop {', '.join(bare)}"] if bare else []
    if metrics.get("closed_pieces", 0):
        parts.append(f"{metrics['closed_pieces']} closed piece(s)")
    return ("  [" + "; ".join(parts) + "]") if parts else ""
