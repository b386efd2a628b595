"""Generic source: a folder of meshes that share one topology, plus one label per face in a text file.

FAUST (SIG17 human-segmentation benchmark layout) is this source with fixed paths and labels; Anny's
sampled bodies go through the same :class:`RawCategory` path.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import trimesh

from data_prep.errors import DataPrepError
from data_prep.geometry import boundary_loops, compact
from data_prep.pipeline import RawCategory, SourceMesh

MESH_SUFFIXES = (".ply", ".obj", ".off", ".stl")


def read_mesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(vertices float64 (n, 3), faces int64 (m, 3)) of a triangle mesh file, without any reordering."""
    path = Path(path)
    if not path.is_file():
        raise DataPrepError(path, "mesh file not found")
    if path.stat().st_size == 0:
        raise DataPrepError(path, "mesh file is empty")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mesh = trimesh.load(path, process=False, force="mesh")
        V = np.asarray(mesh.vertices, dtype=np.float64)
        F = np.asarray(mesh.faces, dtype=np.int64)
    except Exception as err:  # trimesh raises many types for corrupt files
        raise DataPrepError(path, f"cannot read mesh ({type(err).__name__}: {err})") from err
    if len(V) == 0 or len(F) == 0 or F.ndim != 2 or F.shape[1] != 3:
        raise DataPrepError(path, f"mesh file holds no triangle mesh ({len(V)} vertices, faces {F.shape})")
    return np.ascontiguousarray(V), np.ascontiguousarray(F)


def read_labels(path: Path) -> np.ndarray:
    """One label per face, whitespace separated (FAUST's faust_corrected.txt: one integer per line)."""
    path = Path(path)
    if not path.is_file():
        raise DataPrepError(path, "label file not found")
    try:
        tokens = path.read_text(encoding="utf-8").split()
    except (OSError, UnicodeDecodeError) as err:
        raise DataPrepError(path, f"cannot read label file ({err})") from err
    if not tokens:
        raise DataPrepError(path, "label file is empty")
    return np.asarray(tokens, dtype=str)


def list_meshes(folder: Path, pattern: str) -> list[Path]:
    """Mesh files matching the glob ``pattern`` in ``folder``, sorted by name (the first one is the reference)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise DataPrepError(folder, "source folder not found")
    files = sorted(p for p in folder.glob(pattern) if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise DataPrepError(folder, f"no mesh files match {pattern!r} (suffixes {', '.join(MESH_SUFFIXES)})")
    return files


def part_loop_count(V: np.ndarray, F: np.ndarray, mask: np.ndarray, where: str) -> int | None:
    """Number of boundary loops of the faces ``mask`` (all components), None if that part is unusable."""
    from data_prep.geometry import check_manifold

    if len(mask) != len(F) or not mask.any():
        return None
    try:
        Fp, kept = compact(F[mask])
        check_manifold(Fp, where)
        return len(boundary_loops(V[kept], Fp, where))
    except DataPrepError:
        return None


def check_same_topology(
    F0: np.ndarray, V: np.ndarray, F: np.ndarray, loop_counts: dict, path: Path, ref: Path
) -> None:
    """Raise unless F equals the reference faces F0; name a differing loop count when that is the problem."""
    if F.shape == F0.shape and np.array_equal(F, F0):
        return
    for name, (mask, n0) in loop_counts.items():
        n = part_loop_count(V, F, mask, str(path))
        if n0 is not None and n is not None and n != n0:
            raise DataPrepError(
                path, f"category {name}: the part has {n} boundary loops, in the first mesh {ref.name} {n0}"
            )
    raise DataPrepError(path, f"faces differ from the first mesh {ref.name} (meshes must share one topology)")


def fingerprint(files: list[Path]) -> list[tuple[str, int, int]]:
    """(name, size, mtime) of the input files: part of the no-op hash, so changed inputs are re-prepared."""
    return [(str(p), p.stat().st_size, p.stat().st_mtime_ns) for p in files]


def load_generic(
    folder: Path,
    mesh_glob: str,
    labels_file: Path,
    categories: dict[str, list],
    components: dict[str, int] | None = None,
    up: tuple[float, float, float] = (0.0, 1.0, 0.0),
    max_meshes: int | None = None,
) -> list[RawCategory]:
    """Read the folder once and build one RawCategory per requested category.

    Args:
        folder: the source folder. mesh_glob: glob for the mesh files inside it.
        labels_file: per-face labels (relative paths are taken inside ``folder``).
        categories: category name -> list of label values forming the part.
        components: category name -> which connected component (default 0: the largest on the first mesh).
    """
    folder = Path(folder)
    files = list_meshes(folder, mesh_glob)
    if max_meshes is not None:
        files = files[:max_meshes]
    labels_path = Path(labels_file) if Path(labels_file).is_absolute() else folder / labels_file
    labels = read_labels(labels_path)
    V0, F0 = read_mesh(files[0])
    if len(labels) != len(F0):
        raise DataPrepError(labels_path, f"{len(labels)} labels, but {files[0].name} has {len(F0)} faces")
    # loop counts of every category's part on the first mesh, to name the problem if a later mesh differs
    # (prepare() reports a part that is unusable on the first mesh, with its chosen component)
    loop_counts = {}
    for name, values in categories.items():
        mask = np.isin(labels, np.asarray([str(v) for v in values]))
        loop_counts[name] = (mask, part_loop_count(V0, F0, mask, str(files[0])))
    meshes = [SourceMesh(files[0].stem, V0, str(files[0]))]
    for path in files[1:]:
        V, F = read_mesh(path)
        check_same_topology(F0, V, F, loop_counts, path, files[0])
        meshes.append(SourceMesh(path.stem, V, str(path)))
    if len({m.name for m in meshes}) != len(meshes):
        raise DataPrepError(folder, "mesh file names (without suffix) are not unique")
    components = components or {}
    return [
        RawCategory(
            name=name,
            faces=F0,
            face_labels=labels,
            labels=[str(v) for v in values],
            meshes=meshes,
            component=int(components.get(name, 0)),
            up=tuple(up),
            info={"labels_file": str(labels_path), "folder": str(folder)},
        )
        for name, values in categories.items()
    ]
