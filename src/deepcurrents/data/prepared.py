"""Dataset and DataModule over categories prepared by ``data_prep`` (``make prep``).

Layout of ``<root>/<category>/``: ``manifest.json``, ``contact_sheet.png`` and, per mesh, ``<name>.ply``
and ``<name>.npz``. All meshes of a category share one topology (faces, loops), so items can be batched
with the default collate. Independent of the rest of the package: only numpy, torch, Lightning.

Item of :class:`PreparedCategory` (V vertices, F faces, B boundary vertices, L loops):
    name              str
    index             int, position in the category
    vertices          (V, 3) float32, in [-0.49, 0.49]^3, rigidly aligned to the category's first mesh
    faces             (F, 3) int64
    face_normals      (F, 3) float32, unit, right-handed with the face order
    loops             list of L LongTensors, loop i = the same anatomical boundary in every mesh,
                      oriented like the faces (surface on the left, normals up)
    loop_vertices     (B,) int64, the loops concatenated; columns of harmonic_weights follow this order
    loop_offsets      (L + 1,) int64, loop i is loop_vertices[loop_offsets[i]:loop_offsets[i + 1]]
    vertex_loop       (V,) int64, loop id of each vertex, -1 for interior vertices
    harmonic_weights  (V, B) float32, identity on boundary rows, harmonic inside, rows sum to 1: a
                      boundary displacement D (B, 3) extends to the surface as harmonic_weights @ D
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Subset

from deepcurrents.errors import DeepCurrentsError

try:
    import pytorch_lightning as pl
except ImportError:  # pragma: no cover - Lightning is a dependency of the package
    import lightning.pytorch as pl

MANIFEST = "manifest.json"
ARRAY_KEYS = (
    "vertices",
    "faces",
    "face_normals",
    "loop_vertices",
    "loop_offsets",
    "vertex_loop",
    "harmonic_weights",
)


class PreparedDataError(DeepCurrentsError, FileNotFoundError):
    """A prepared category is missing or incomplete."""


def available_categories(root: str | Path) -> list[str]:
    """Names of the complete prepared categories under ``root`` (those with a manifest)."""
    root = Path(root)
    if not root.is_dir():
        return []
    return sorted(p.name for p in root.iterdir() if not p.name.startswith(".") and (p / MANIFEST).is_file())


def split_loops(loop_vertices, loop_offsets) -> list:
    """The loops of a prepared mesh: loop i is loop_vertices[loop_offsets[i]:loop_offsets[i + 1]]."""
    off = [int(o) for o in loop_offsets]
    return [loop_vertices[off[k] : off[k + 1]] for k in range(len(off) - 1)]


class PreparedCategory(Dataset):
    """The meshes of one prepared category, as dicts of torch tensors (see module docstring).

    Args:
        root: the prepared-data folder (``data/prepared`` by default of ``make prep``).
        category: e.g. ``hands``, ``heads``, ``feet``, ``torsos``, ``arms``, ``forearms``.
        in_memory: load every mesh once at construction (fast epochs; a category is ~10-120 MB).
    """

    def __init__(self, root: str | Path, category: str, in_memory: bool = False):
        self.root = Path(root)
        self.category = category
        self.folder = self.root / category
        manifest_path = self.folder / MANIFEST
        if not manifest_path.is_file():
            have = available_categories(self.root)
            raise PreparedDataError(
                f"{manifest_path}: prepared category {category!r} not found "
                f"(available under {self.root}: {have or 'none'}); run `make prep` first "
                f"(python -m data_prep)"
            )
        self.manifest = json.loads(manifest_path.read_text())
        self.names: list[str] = list(self.manifest["meshes"])
        missing = [n for n in self.names if not (self.folder / f"{n}.npz").is_file()]
        if missing:
            raise PreparedDataError(
                f"{self.folder}: {len(missing)} mesh files listed in the manifest are missing "
                f"(e.g. {missing[0]}.npz); rerun `make prep` with force=true"
            )
        self._cache = [self._load(i) for i in range(len(self.names))] if in_memory else None

    @property
    def loop_sizes(self) -> list[int]:
        return list(self.manifest["loop_sizes"])

    @property
    def n_loops(self) -> int:
        return int(self.manifest["n_loops"])

    def __len__(self) -> int:
        return len(self.names)

    def _load(self, i: int) -> dict:
        path = self.folder / f"{self.names[i]}.npz"
        with np.load(path) as z:
            arrays = {k: torch.from_numpy(np.array(z[k])) for k in ARRAY_KEYS}
        arrays["loops"] = split_loops(arrays["loop_vertices"], arrays["loop_offsets"])
        arrays["name"] = self.names[i]
        arrays["index"] = i
        return arrays

    def __getitem__(self, i: int) -> dict:
        if not -len(self) <= i < len(self):
            raise IndexError(f"{self.category}: index {i} out of range for {len(self)} meshes")
        i = i % len(self)
        if self._cache is not None:
            return dict(self._cache[i])
        return self._load(i)


class PreparedDataModule(pl.LightningDataModule):
    """Train/validation split of one prepared category (a seeded random split, fixed per seed).

    Args:
        root, category, in_memory: as for :class:`PreparedCategory`.
        batch_size: meshes per batch (meshes of a category share topology, so the default collate works).
        val_fraction: fraction of meshes held out for validation (0: no validation loader).
        seed: seeds the split.
        num_workers: DataLoader workers.
    """

    def __init__(
        self,
        root: str | Path = "data/prepared",
        category: str = "hands",
        batch_size: int = 1,
        val_fraction: float = 0.0,
        seed: int = 0,
        num_workers: int = 0,
        in_memory: bool = False,
    ):
        super().__init__()
        if not 0.0 <= val_fraction < 1.0:
            raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
        self.root, self.category = root, category
        self.batch_size, self.val_fraction, self.seed = batch_size, val_fraction, seed
        self.num_workers, self.in_memory = num_workers, in_memory
        self.dataset: PreparedCategory | None = None
        self.train_set: Subset | None = None
        self.val_set: Subset | None = None

    def setup(self, stage: str | None = None) -> None:
        if self.dataset is not None:
            return
        self.dataset = PreparedCategory(self.root, self.category, in_memory=self.in_memory)
        n = len(self.dataset)
        perm = torch.randperm(n, generator=torch.Generator().manual_seed(self.seed)).tolist()
        n_val = round(self.val_fraction * n)
        self.val_set = Subset(self.dataset, sorted(perm[:n_val])) if n_val else None
        self.train_set = Subset(self.dataset, sorted(perm[n_val:]))

    def train_dataloader(self) -> DataLoader:
        return DataLoader(
            self.train_set, batch_size=self.batch_size, shuffle=True, num_workers=self.num_workers,
            generator=torch.Generator().manual_seed(self.seed),
        )

    def val_dataloader(self) -> DataLoader | list:
        if self.val_set is None:
            return []
        return DataLoader(self.val_set, batch_size=self.batch_size, shuffle=False, num_workers=self.num_workers)
