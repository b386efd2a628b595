"""The pipeline shared by every source: part selection → one component → compact → center → align → one
scale per category → oriented, consistently indexed loops → harmonic weights → atomic write.

Every source (Anny, FAUST, generic folder) produces a :class:`RawCategory`: meshes that share one face
array, plus one label per face. Nothing is written until the whole category has been computed and checked.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from data_prep.errors import DataPrepError
from data_prep.geometry import (
    boundary_loops,
    check_manifold,
    check_mesh,
    compact,
    face_components,
    face_normals,
    kabsch_rotation,
    order_components,
)
from data_prep.harmonic import harmonic_weights

# Every prepared mesh fits [-FIT_HALF_EXTENT, FIT_HALF_EXTENT]^3: the paper's [-0.5, 0.5]^3 box, 0.01
# inside it so no vertex lies on the box faces (sampling boxes and grids stay strictly around the data).
FIT_HALF_EXTENT = 0.49
# Bumped whenever the output format or the pipeline's maths change: part of the no-op rerun hash.
PIPELINE_VERSION = 2
MANIFEST = "manifest.json"
CONTACT_SHEET = "contact_sheet.png"


@dataclass
class SourceMesh:
    name: str  # output file stem, unique within the category
    vertices: np.ndarray  # (n_source_vertices, 3)
    where: str  # what error messages name: the source file, or a description


@dataclass
class RawCategory:
    name: str
    faces: np.ndarray  # (n_source_faces, 3) int64, shared by all meshes
    face_labels: np.ndarray  # (n_source_faces,) str labels
    labels: list[str]  # labels whose faces form the part
    meshes: list[SourceMesh]
    component: int = 0  # which connected component of the part (order: largest first, ties by centroid)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)  # world up, for the contact sheet camera
    view: tuple[float, float, float] | None = None  # contact sheet view direction (None: automatic)
    info: dict = field(default_factory=dict)  # source-specific facts for the manifest (per-mesh parameters, ...)


@dataclass
class PreparedMesh:
    name: str
    vertices: np.ndarray  # (V, 3) float64, in the category's box
    harmonic_weights: np.ndarray  # (V, n_boundary_vertices)
    rotation: np.ndarray  # (3, 3): vertices = scale * (source - center) @ rotation.T
    center: np.ndarray  # (3,) source-space centroid


@dataclass
class PreparedCategory:
    name: str
    faces: np.ndarray  # (F, 3) int64
    loops: list[np.ndarray]  # oriented, indexed consistently across meshes
    source_vertex_index: np.ndarray  # (V,) index of each vertex in the source meshes
    source_face_index: np.ndarray  # (F,) index of each face in the source face array
    scale: float
    meshes: list[PreparedMesh]
    up: tuple[float, float, float]
    view: tuple[float, float, float] | None
    component_sizes: list[int]  # face counts of the part's components on the first mesh, chosen one included


def select_part(raw: RawCategory) -> tuple[np.ndarray, np.ndarray]:
    """Face indices (into raw.faces) of the chosen component of the part, decided on the first mesh."""
    first = raw.meshes[0]
    mask = np.isin(raw.face_labels, np.asarray(raw.labels, dtype=str))
    if not mask.any():
        present = sorted(set(raw.face_labels.tolist()))[:20]
        raise DataPrepError(first.where, f"labels {raw.labels} select no faces (labels present: {present})")
    part_faces = np.nonzero(mask)[0]
    comps = order_components(first.vertices, raw.faces[part_faces], face_components(raw.faces[part_faces]))
    if not 0 <= raw.component < len(comps):
        raise DataPrepError(first.where, f"component {raw.component} requested, the part has {len(comps)}")
    return part_faces[comps[raw.component]], [int(c.sum()) for c in comps]


def prepare(raw: RawCategory, progress=None, laplacian: str = "cotangent") -> PreparedCategory:
    """Run the whole pipeline on one category, in memory. Raises DataPrepError on bad input.

    ``laplacian``: for the harmonic weights, see :func:`data_prep.harmonic.harmonic_weights`.
    ``progress(n)`` is called after each mesh's harmonic weights (for a progress bar)."""
    if not raw.meshes:
        raise DataPrepError(raw.name, "category has no meshes")
    if len(raw.face_labels) != len(raw.faces):
        raise DataPrepError(
            raw.info.get("labels_file", raw.name),
            f"{len(raw.face_labels)} face labels for {len(raw.faces)} faces",
        )
    for m in raw.meshes:
        check_mesh(m.vertices, raw.faces, m.where)
    face_index, component_sizes = select_part(raw)
    F, kept = compact(raw.faces[face_index])
    where0 = raw.meshes[0].where
    check_manifold(F, where0)
    centers = [m.vertices[kept].mean(axis=0) for m in raw.meshes]
    centered = [m.vertices[kept] - c for m, c in zip(raw.meshes, centers)]
    loops = boundary_loops(centered[0], F, where0)
    rotations = [kabsch_rotation(P, centered[0]) for P in centered]
    aligned = [P @ R.T for P, R in zip(centered, rotations)]
    extent = max(float(np.abs(P).max()) for P in aligned)
    if extent <= 0:
        raise DataPrepError(where0, "the selected part is a single point")
    scale = FIT_HALF_EXTENT / extent
    boundary = np.concatenate(loops)
    meshes = []
    for m, P, R, c in zip(raw.meshes, aligned, rotations, centers):
        V = P * scale
        meshes.append(PreparedMesh(m.name, V, harmonic_weights(V, F, boundary, m.where, laplacian), R, c))
        if progress is not None:
            progress(1)
    return PreparedCategory(raw.name, F, loops, kept, face_index, scale, meshes, raw.up, raw.view, component_sizes)


def config_hash(config: dict) -> str:
    """Stable hash of a JSON-able config (plus the pipeline version): the no-op rerun key."""
    payload = json.dumps({"pipeline_version": PIPELINE_VERSION, **config}, sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def is_up_to_date(category_dir: Path, hash_: str) -> bool:
    """True if the category folder holds a complete output made with this config hash."""
    try:
        manifest = json.loads((category_dir / MANIFEST).read_text())
    except (OSError, ValueError):
        return False
    return manifest.get("config_hash") == hash_


def library_versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for pkg in ["numpy", "scipy", "libigl", "trimesh", "torch", "anny", "warp-lang", "matplotlib"]:
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            pass
    return out


def write_npz(path: Path, cat: PreparedCategory, mesh: PreparedMesh) -> None:
    """One mesh's arrays (see README of data_prep / src/deepcurrents/data/prepared.py for the keys)."""
    offsets = np.cumsum([0] + [len(loop) for loop in cat.loops]).astype(np.int64)
    vertex_loop = np.full(len(mesh.vertices), -1, dtype=np.int64)
    for i, loop in enumerate(cat.loops):
        vertex_loop[loop] = i
    np.savez_compressed(
        path,
        vertices=mesh.vertices.astype(np.float32),
        faces=cat.faces.astype(np.int64),
        face_normals=face_normals(mesh.vertices, cat.faces, dtype=None).astype(np.float32),
        loop_vertices=np.concatenate(cat.loops).astype(np.int64),
        loop_offsets=offsets,
        vertex_loop=vertex_loop,
        harmonic_weights=mesh.harmonic_weights.astype(np.float32),
        source_vertex_index=cat.source_vertex_index.astype(np.int64),
        source_face_index=cat.source_face_index.astype(np.int64),
        scale=np.float64(cat.scale),
        rotation=mesh.rotation,
        center=mesh.center,
    )


def write_category(
    cat: PreparedCategory,
    out_root: Path,
    manifest: dict,
    contact_sheet_meshes: int = 16,
) -> Path:
    """Write a category atomically: everything goes to a hidden temporary folder, which then replaces
    ``out_root/<name>`` by rename. An interrupted run leaves at most a hidden ``.<name>.tmp-*`` folder
    (removed by the next run), never a half-written category."""
    from data_prep.contact_sheet import write_contact_sheet

    out_root.mkdir(parents=True, exist_ok=True)
    final = out_root / cat.name
    tmp = out_root / f".{cat.name}.tmp-{os.getpid()}-{time.time_ns()}"
    tmp.mkdir()
    try:
        for mesh in cat.meshes:
            trimesh.Trimesh(mesh.vertices, cat.faces, process=False).export(tmp / f"{mesh.name}.ply")
            write_npz(tmp / f"{mesh.name}.npz", cat, mesh)
        write_contact_sheet(
            tmp / CONTACT_SHEET,
            cat.name,
            [m.name for m in cat.meshes],
            [m.vertices for m in cat.meshes],
            cat.faces,
            cat.loops,
            np.asarray(cat.up),
            view=cat.view,
            max_meshes=contact_sheet_meshes,
        )
        full = {
            **manifest,
            "category": cat.name,
            "count": len(cat.meshes),
            "meshes": [m.name for m in cat.meshes],
            "n_vertices": len(cat.meshes[0].vertices),
            "n_faces": len(cat.faces),
            "n_loops": len(cat.loops),
            "loop_sizes": [len(loop) for loop in cat.loops],
            "n_boundary_vertices": int(sum(len(loop) for loop in cat.loops)),
            "scale": cat.scale,
            "component_sizes": cat.component_sizes,
            # cotangent weights are negative on obtuse triangles, so harmonic weights can leave [0, 1]
            "harmonic_weight_range": [
                float(min(m.harmonic_weights.min() for m in cat.meshes)),
                float(max(m.harmonic_weights.max() for m in cat.meshes)),
            ],
            "fit_half_extent": FIT_HALF_EXTENT,
            "pipeline_version": PIPELINE_VERSION,
            "library_versions": library_versions(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        (tmp / MANIFEST).write_text(json.dumps(full, indent=1, default=_json_default))
        old = None
        if final.exists():
            old = out_root / f".{cat.name}.old-{os.getpid()}-{time.time_ns()}"
            os.rename(final, old)
        os.rename(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return final


def remove_stale_temporaries(out_root: Path) -> None:
    """Delete hidden temporary folders left by interrupted runs (never a finished category).

    An interruption between the two renames of :func:`write_category` leaves the previous output as
    ``.<name>.old-*`` and no ``<name>``: that previous output is put back."""
    if not out_root.is_dir():
        return
    for p in out_root.iterdir():
        if p.is_dir() and p.name.startswith(".") and ".old-" in p.name:
            name = p.name[1:].split(".old-")[0]
            if not (out_root / name).exists():
                os.rename(p, out_root / name)
            else:
                shutil.rmtree(p, ignore_errors=True)
        elif p.is_dir() and p.name.startswith(".") and ".tmp-" in p.name:
            shutil.rmtree(p, ignore_errors=True)


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)
