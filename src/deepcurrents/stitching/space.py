"""A stitched shape space: one boundary-conditioned shape space per part (`exp=stitch_space`), decoded at shared loops.

Each part's shape space is trained on that part of every prepared body (code j is body j), its encoders reading
the part's loops. The loops are the seams, so a body is decoded by handing every part its loops and a code:

- **a seam edit**: body b's codes, its loops with one seam edited in the body's frame (`stitching.edit`); both
  parts of that seam read the edited curve, and nothing is refit;
- **two bodies part by part**: at t ∈ [0, 1], every part's code is (1 − t) z_a + t z_b and every loop is the
  vertex-wise blend of the two bodies' loops in the source frame (pose and shape), taken into the part's frame
  blended the same way (centre and scale linearly, rotation along the geodesic). Two parts sharing a seam blend
  the same source vertices, so they read one curve and weld again.

The decoded parts are meshed in their prepared frames and taken back to the source frame with the frame they were
decoded in; `stitching.assembly` welds and measures them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deepcurrents.checkpoint import load_shape_space
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.errors import DeepCurrentsError
from deepcurrents.evaluation.shape_space import decode_surface
from deepcurrents.geometry.loops import blend_loops
from deepcurrents.stitching.assembly import AssemblyError, PartRun, read_parts
from deepcurrents.stitching.seams import read_body_parts, seams_of, to_prepared_frame, to_source_frame

# Where a shape-space run keeps its weights, relative to the run folder (callbacks/default.yaml's checkpoint).
SPACE_CHECKPOINT = Path("checkpoints") / "last.ckpt"
# Marching-cubes grid per axis when a body is decoded: the part reconstructions' final extraction (exp=stitch_part),
# so that seam gaps compare with theirs at the same grid spacing.
DEFAULT_DECODE_RESOLUTION = 128


@dataclass
class PartSpace:
    """One part's trained shape space: the run folder, its category and prepared root, the network and config."""

    folder: Path
    category: str
    root: Path
    field: object
    cfg: object

    @property
    def num_shapes(self) -> int:
        return int(self.field.num_shapes)


def read_part_space(folder: Path) -> PartSpace:
    """A run of `exp=stitch_space` (config.yaml + checkpoints/last.ckpt) as a `PartSpace`."""

    folder = Path(folder)
    ckpt = folder / SPACE_CHECKPOINT
    if not ckpt.is_file():
        raise AssemblyError(f"{folder}: no {SPACE_CHECKPOINT} (the run did not save its weights); train it with "
                            "python src/train.py -m --config-dir sweeps --config-name stitch_space")
    try:
        field, cfg = load_shape_space(ckpt)
    except DeepCurrentsError as err:
        raise AssemblyError(str(err)) from None
    field.eval()
    return PartSpace(folder, str(cfg.data.category), Path(str(cfg.data.root)), field, cfg)


def find_part_spaces(paths) -> dict[str, PartSpace]:
    """{part: its shape space} from run folders or folders of run folders (a multirun's sweep folder)."""
    spaces = read_parts(paths, "part shape spaces",
                        "python src/train.py -m --config-dir sweeps --config-name stitch_space", read_part_space)
    roots = {s.root.resolve() for s in spaces.values()}
    if len(roots) > 1:
        raise AssemblyError("the shape spaces were trained on different prepared data: " + ", ".join(
            f"{s.category} on {s.root}" for s in spaces.values()))
    return spaces


def check_body(spaces: dict[str, PartSpace], body: int, what: str = "body") -> None:
    """Refuse a body that is not a training shape (with a code) of every part's shape space."""
    n = min(s.num_shapes for s in spaces.values())
    if not 0 <= body < n:
        raise AssemblyError(f"{what}={body}: the part shape spaces have codes for bodies 0..{n - 1}")


def blended_frame(a: dict, b: dict, t: float) -> dict:
    """A part's prepared frame a share t of the way from body a's to body b's: {scale, rotation (3, 3), center}.

    prepared = scale · (source − center) @ rotationᵀ (data_prep); the scale and centre are blended linearly and the
    rotation along the geodesic (scipy's Slerp), so t = 0 and 1 give the two bodies' frames exactly."""
    from scipy.spatial.transform import Rotation, Slerp

    rots = Rotation.from_matrix(np.stack([np.asarray(a["rotation"], np.float64), np.asarray(b["rotation"], np.float64)]))
    rotation = Slerp([0.0, 1.0], rots)([t]).as_matrix()[0]
    if t in (0.0, 1.0):  # exactly the body's own frame (Slerp's round trip is only close)
        rotation = np.asarray((a if t == 0.0 else b)["rotation"], np.float64)
    return {"scale": (1 - t) * float(a["scale"]) + t * float(b["scale"]), "rotation": rotation,
            "center": (1 - t) * np.asarray(a["center"], np.float64) + t * np.asarray(b["center"], np.float64)}


def blended_loops(a: dict, b: dict, t: float) -> list[np.ndarray]:
    """A part's loops (n_i, 3) in the source frame, vertex-wise (1 − t)·body a's + t·body b's (every body is cut
    along the same source vertices, so loop vertex k is the same anatomical point in both)."""
    return blend_loops([to_source_frame(np.asarray(a["vertices"])[lp], a) for lp in a["loops"]],
                       [to_source_frame(np.asarray(b["vertices"])[lp], b) for lp in b["loops"]], t)


def decode_part(space: PartSpace, code, loops: list[np.ndarray], resolution: int, what: str
                ) -> tuple[np.ndarray, np.ndarray]:
    """The part decoded from `code` (latent_dim,) at `loops` [(n_i, 3), prepared frame], meshed with the run's own
    `mesh:` settings at `resolution`: (vertices, faces) in the prepared frame, oriented along −ω. `AssemblyError`
    when the current has no surface in the box (`what` says which code and loops, e.g. "for body 0")."""
    import torch

    cfg = space.cfg
    mesh = MeshSettings.from_config(cfg.get("mesh"))
    with torch.no_grad():
        v, f, _, _ = decode_surface(space.field, torch.as_tensor(code), [torch.as_tensor(lp) for lp in loops],
                                    list(cfg.data.mesh_bounds), resolution, mesh.prune_delta,
                                    mesh.trim_outside_boundary, mesh.adaptive)
    if not len(f):
        raise AssemblyError(f"{space.category}: its shape space decodes no surface {what}; train it longer")
    return np.asarray(v, np.float64), np.asarray(f, np.int64)


def code_of(space: PartSpace, body: int):
    """Body `body`'s identity code in a part's shape space, (latent_dim,)."""
    return space.field.codes.weight[body].detach()


def grid_spacing(space: PartSpace, resolution: int) -> float:
    lo, hi = (float(x) for x in space.cfg.data.mesh_bounds)
    return (hi - lo) / (resolution - 1)


def decoded_runs(spaces: dict[str, PartSpace], body: int, part_loops: dict[str, list[np.ndarray]] | None = None,
                 resolution: int = DEFAULT_DECODE_RESOLUTION) -> dict[str, PartRun]:
    """Body `body` decoded part by part from its codes, as `PartRun`s for `assemble_body` (prepared frames).

    part_loops: {part: its loops (n_i, 3) in its prepared frame} replacing that part's prepared loops (an edited
    seam's two parts, `stitching.edit.edited_part_loops`); every other part reads its own prepared loops."""

    root = next(iter(spaces.values())).root
    arrays = read_body_parts(root, body, list(spaces))
    runs = {}
    for name, space in spaces.items():
        a = arrays[name]
        loops = (part_loops or {}).get(name) or [np.asarray(a["vertices"], np.float64)[lp] for lp in a["loops"]]
        v, f = decode_part(space, code_of(space, body), loops, resolution, f"for body {body}")
        runs[name] = PartRun(space.folder, name, body, root, v, f, grid_spacing(space, resolution))
    return runs


def blended_body(spaces: dict[str, PartSpace], body_a: int, body_b: int, t: float, resolution: int = DEFAULT_DECODE_RESOLUTION):
    """Bodies a and b blended part by part at t (module docstring), in the source frame.

    Returns (parts {part: (vertices, faces)}, loops {part: its blended loops (n_i, 3)}, seams {name: (part a,
    part b, polyline (n, 3))}, spacing {part: the extraction's grid spacing in source units}), all in the source
    frame; the seams as `seams.body_in_source_frame` names them."""

    root = next(iter(spaces.values())).root
    names = list(spaces)
    A, B = read_body_parts(root, body_a, names), read_body_parts(root, body_b, names)
    parts, spacing, source_loops = {}, {}, {}
    for name, space in spaces.items():
        frame = blended_frame(A[name], B[name], t)
        source_loops[name] = blended_loops(A[name], B[name], t)
        loops = [to_prepared_frame(lp, frame) for lp in source_loops[name]]
        code = (1 - t) * code_of(space, body_a) + t * code_of(space, body_b)
        v, f = decode_part(space, code, loops, resolution, f"between bodies {body_a} and {body_b} at t={t:g}")
        parts[name] = (to_source_frame(v, frame), f)
        spacing[name] = grid_spacing(space, resolution) / frame["scale"]
    _, seams = seams_of(A)
    polylines = {f"{s.part_a}-{s.part_b}": (s.part_a, s.part_b, source_loops[s.part_a][s.loop_a]) for s in seams}
    return parts, source_loops, polylines, spacing
