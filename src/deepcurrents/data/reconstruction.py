"""Data for single-surface reconstruction (§5.2): one target mesh Σ with boundary Γ, fresh samples every step.

Each batch (leading batch dimension 1) carries what the reconstruction objective needs, all computed here on
the CPU so that the training step only evaluates the network:
    points          (1, N, 3)     uniform in U (the current loss)
    segments        (1, S, 2, 3)  Γ, the border of Σ (α and the boundary weights)
    metric_normals  (1, N, 3)     n of eq. 22 at the closest point of Σ; 0 where that point is on Γ (Euclidean)
    metric_weights  (1, N)        w of eq. 23: Gaussian in d_Γ for the first half of the points, 1 for the rest
    surface_points  (1, M, 3)     uniform by area on Σ (the surface loss, eq. 24)
    surface_normals (1, M, 3)     their face normals, oriented like the faces and loops
    surface_eps     (1, M)        ε ~ U[0.0199, 0.0201]

The target is a prepared mesh (``category`` + ``index`` under ``root``) or any mesh file (``mesh_path``).
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dc_field
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader

from deepcurrents.config.data import BodyPartData as BodyPartSettings
from deepcurrents.config.data import ReconstructionData as ReconstructionSettings
from deepcurrents.data.importance import BendSurfaceSampler, NearSurfaceSampler
from deepcurrents.data.prepared import PreparedCategory
from deepcurrents.data.sampling import StepStream, uniform_box
from deepcurrents.errors import DeepCurrentsError
from deepcurrents.geometry.biot_savart import loops_to_segments
from deepcurrents.geometry.mesh_ops import face_areas_torch, face_normals, manifold_problem
from deepcurrents.riemannian_metric import metric_normals, sample_weights

# The defaults of a reconstruction's data (config.data: each written there once).
_D = ReconstructionSettings()
_B = BodyPartSettings()
# Targets live in [-0.5, 0.5]³ (§5.2); a mesh outside it is an error (or rescaled with fit_to_box).
TARGET_HALF_EXTENT = 0.5
# Half extent a mesh is rescaled to with fit_to_box (as data_prep does: a margin inside the box).
FIT_HALF_EXTENT = 0.49



class ReconstructionDataError(DeepCurrentsError, ValueError):
    """A target mesh that cannot be reconstructed as an open surface in the box."""


@dataclass
class TargetSurface:
    """An open triangle mesh with its boundary loops oriented like its faces.

    vertices (V, 3) float32, faces (F, 3) int64, face_normals (F, 3) float32 unit and right-handed with the face
    order, loops: vertex indices of each border loop, traversed with the surface on the left (Stokes).
    """

    name: str
    vertices: torch.Tensor
    faces: torch.Tensor
    face_normals: torch.Tensor
    loops: list[torch.Tensor] = dc_field(default_factory=list)

    def segments(self) -> torch.Tensor:
        """Γ as (S, 2, 3) float32 segments."""
        return loops_to_segments([self.vertices[lp] for lp in self.loops])

    def loop_points(self) -> list[np.ndarray]:
        return [self.vertices[lp].numpy() for lp in self.loops]

    @property
    def face_areas(self) -> torch.Tensor:
        """(F,) float64."""
        return face_areas_torch(self.vertices.double(), self.faces)


def oriented_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Border loops of a mesh, each traversed like the directed edges of its faces (surface on the left)."""
    import igl

    f = np.ascontiguousarray(faces, dtype=np.int64)
    directed = {(int(a), int(b)) for tri in f for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))}
    loops = []
    for lp in igl.boundary_loop_all(f):
        lp = np.asarray(lp, dtype=np.int64)
        if len(lp) and (int(lp[0]), int(lp[1])) not in directed:
            lp = lp[::-1].copy()
        loops.append(lp)
    return loops


def check_target(target: TargetSurface, half_extent: float = TARGET_HALF_EXTENT) -> None:
    """Refuse a closed mesh (no Γ: nothing to reconstruct as a current with boundary) or one outside the box."""
    if not target.loops:
        raise ReconstructionDataError(f"{target.name}: the target mesh is closed (no boundary loop); DeepCurrents "
                                      "represents surfaces with boundary: cut it open first")
    extent = float(target.vertices.abs().max())
    if extent > half_extent:
        raise ReconstructionDataError(f"{target.name}: the target reaches |x|∞ = {extent:.4f} > {half_extent}: it does "
                                      f"not fit [-{half_extent}, {half_extent}]³ (set data.fit_to_box=true to rescale "
                                      "it, or rescale the file)")


def read_target_mesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float64 and triangles (F, 3) int64 of a mesh file, or `ReconstructionDataError` naming the
    file and the problem (unreadable, empty, not triangles, non-finite coordinates, face indices out of range,
    degenerate faces)."""
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=False)
        v = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
        f = np.asarray(mesh.faces, dtype=np.int64)
    except Exception as e:  # noqa: BLE001 - every unreadable file becomes one clear error
        raise ReconstructionDataError(f"target mesh {path}: not a readable mesh ({type(e).__name__}: {e})") from None
    if len(v) == 0 or f.size == 0:
        raise ReconstructionDataError(f"target mesh {path}: no {'vertices' if len(v) == 0 else 'faces'}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ReconstructionDataError(f"target mesh {path}: faces must be triangles, got shape {f.shape}")
    if not np.isfinite(v).all():
        raise ReconstructionDataError(f"target mesh {path}: {int((~np.isfinite(v)).any(1).sum())} vertices have "
                                      "NaN or infinite coordinates")
    if f.min() < 0 or f.max() >= len(v):
        raise ReconstructionDataError(f"target mesh {path}: face indices out of range [0, {len(v)})")
    if (f[:, 0] == f[:, 1]).any() or (f[:, 1] == f[:, 2]).any() or (f[:, 0] == f[:, 2]).any():
        raise ReconstructionDataError(f"target mesh {path}: faces that repeat a vertex")
    problem = manifold_problem(f)
    if problem:
        raise ReconstructionDataError(f"target mesh {path}: {problem}")
    return v, f


def load_target(root: str | Path = "data/prepared", category: str | None = "hands", index: int = 0,
                mesh_path: str | Path | None = None, fit_to_box: bool = False) -> TargetSurface:
    """The target: a mesh file if `mesh_path` is given, else prepared mesh `index` of `category` under `root`."""
    if mesh_path:
        path = Path(mesh_path)
        if not path.is_file():
            raise ReconstructionDataError(f"target mesh {path} does not exist")
        v, f = read_target_mesh(path)
        if fit_to_box:
            lo, hi = v.min(0), v.max(0)
            if float((hi - lo).max()) <= 0:
                raise ReconstructionDataError(f"target mesh {path}: all vertices coincide; nothing to rescale")
            v = (v - 0.5 * (lo + hi)) * (2 * FIT_HALF_EXTENT / float((hi - lo).max()))
        name = path.stem
        loops = oriented_loops(f)
        fn = face_normals(v, f, dtype=None)
    else:
        prepared = PreparedCategory(root, category)
        if not 0 <= index < len(prepared):
            raise ReconstructionDataError(f"data.index={index}: {category} under {root} has meshes 0..{len(prepared) - 1}")
        item = prepared[index]
        v, f = item["vertices"].double().numpy(), item["faces"].numpy()
        fn = item["face_normals"].double().numpy()
        loops = [lp.numpy() for lp in item["loops"]]
        name = f"{category}/{item['name']}"
        if fit_to_box:
            raise ReconstructionDataError("fit_to_box applies to mesh files; prepared meshes are already scaled")
    target = TargetSurface(name, torch.from_numpy(v).float(), torch.from_numpy(f).long(),
                           torch.from_numpy(fn).float(), [torch.from_numpy(np.asarray(lp)).long() for lp in loops])
    check_target(target)
    return target


class ReconstructionStream(StepStream):
    """Endless batches for one target (see the module docstring), one per training step from `start`.

    The samples of step k depend on (seed, k) only (`deepcurrents.data.sampling.step_generator`), so a resumed
    run draws what the uninterrupted run would have. With W DataLoader workers, worker i produces steps
    start + i, start + i + W, ...; the DataLoader interleaves workers in turn, which keeps the step order.
    """

    def __init__(self, target: TargetSurface, points_per_step: int = _D.points_per_step,
                 surface_points_per_step: int = _D.surface_points_per_step, domain=_D.domain,
                 boundary_weighted_fraction: float = _D.boundary_weighted_fraction,
                 boundary_sigma: float = _D.boundary_sigma, surface_eps=_D.surface_eps, seed: int = 0,
                 start: int = 0, near_surface_fraction: float = _D.near_surface_fraction,
                 near_surface_radius: float = _D.near_surface_radius, near_surface_occupancy: str = "distance",
                 surface_bend_fraction: float = _D.surface_bend_fraction):
        self.target = target
        self.segments = target.segments()
        self.n, self.m = points_per_step, surface_points_per_step
        self.domain, self.eps = tuple(domain), tuple(surface_eps)
        self.fraction, self.sigma = boundary_weighted_fraction, boundary_sigma
        self.seed, self.start = seed, start
        self._areas = target.face_areas
        self.near = None
        if near_surface_fraction > 0:
            self.near = NearSurfaceSampler(target.vertices, target.faces, self.domain, near_surface_fraction,
                                           near_surface_radius, occupancy=near_surface_occupancy)
        self.bend = None
        if surface_bend_fraction != 0:
            self.bend = BendSurfaceSampler(target.vertices, target.faces, surface_bend_fraction)

    def _ambient_points(self, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor | None]:
        """N points of U for the current loss and their importance weights (None: uniform, weight 1)."""
        if self.near is None:
            return uniform_box(self.n, *self.domain, generator=generator), None
        return self.near.sample(self.n, generator)

    def sample(self, generator: torch.Generator) -> dict:
        t, seg = self.target, self.segments
        pts, importance = self._ambient_points(generator)
        weights = sample_weights(pts, seg, self.fraction, self.sigma)
        if importance is not None:
            weights = weights * importance.to(weights.dtype)
        normals, _ = metric_normals(pts, t.vertices, t.faces, t.face_normals, seg)
        if self.bend is None:
            face, surface_weights = torch.multinomial(self._areas, self.m, replacement=True, generator=generator), None
        else:
            face, surface_weights = self.bend.faces(self.m, generator)
        uv = torch.rand(self.m, 2, generator=generator, dtype=torch.float64)
        flip = uv.sum(1) > 1
        uv[flip] = 1 - uv[flip]
        tri = t.vertices.double()[t.faces[face]]
        surf = tri[:, 0] + uv[:, :1] * (tri[:, 1] - tri[:, 0]) + uv[:, 1:] * (tri[:, 2] - tri[:, 0])
        lo, hi = self.eps
        eps = lo + (hi - lo) * torch.rand(self.m, generator=generator)
        batch = {"points": pts, "segments": seg, "metric_normals": normals, "metric_weights": weights.float(),
                 "surface_points": surf.float(), "surface_normals": t.face_normals[face], "surface_eps": eps}
        if surface_weights is not None:
            batch["surface_weights"] = surface_weights.float()
        return {k: v[None] for k, v in batch.items()}

    def draw(self, generator: torch.Generator, step: int) -> dict:
        return self.sample(generator)


class ReconstructionData(pl.LightningDataModule):
    """One target surface and its per-step samples (`deepcurrents.evaluation.reconstruction` compares a current
    with the target).

    Args:
        root, category, index: a prepared mesh (``data/prepared/<category>``, position `index`).
        mesh_path: any mesh file instead (overrides category/index); fit_to_box rescales it into the box.
        points_per_step: N uniform samples of U per step (paper: 4000).
        surface_points_per_step: M samples on Σ per step for the surface loss (paper: 4000).
        domain: U = [lo, hi]³ (paper: [-1, 1]³).
        boundary_weighted_fraction: share of the N samples with the Gaussian weight of eq. 23 (paper: ½; 0: off).
        boundary_sigma: σ of eq. 23 (paper: 0.1).
        surface_eps: range of ε in eq. 24 (paper: [0.0199, 0.0201]).
        mesh_bounds: box over which the current is meshed for evaluation (the comparison's settings are the run's
            `eval:`, `deepcurrents.config.evaluation.ReconstructionEval`).
        seed: seed of the sample stream. num_workers: DataLoader workers (0: samples in the main process).
        near_surface_fraction, near_surface_radius: importance sampling of the current loss
            (`deepcurrents.data.importance`): this share of the N points is drawn uniformly from the voxels
            within the radius of Σ (Γ lies on Σ), with weights that keep the loss an unbiased estimate of the
            paper's E_U; 0 (the default) is the paper's uniform sampling.
        surface_bend_fraction: importance sampling of the surface loss (`BendSurfaceSampler`): this share of
            its points is drawn on faces in proportion to area × bend angle, reweighted; 0 (default): area sampling.
    """

    def __init__(self, root: str = "data/prepared", category: str | None = _D.category, index: int = _D.index,
                 mesh_path: str | None = _D.mesh_path, fit_to_box: bool = _D.fit_to_box,
                 points_per_step: int = _D.points_per_step, surface_points_per_step: int = _D.surface_points_per_step,
                 domain=_D.domain, boundary_weighted_fraction: float = _D.boundary_weighted_fraction,
                 boundary_sigma: float = _D.boundary_sigma, surface_eps=_D.surface_eps, mesh_bounds=_D.mesh_bounds,
                 seed: int = 0, num_workers: int = _D.num_workers, near_surface_fraction: float = _D.near_surface_fraction,
                 near_surface_radius: float = _D.near_surface_radius,
                 surface_bend_fraction: float = _D.surface_bend_fraction):
        super().__init__()
        self.target = load_target(root, category, index, mesh_path, fit_to_box)
        self.domain, self.mesh_bounds = tuple(domain), tuple(mesh_bounds)
        if min(self.domain) > -TARGET_HALF_EXTENT or max(self.domain) < TARGET_HALF_EXTENT:
            raise ReconstructionDataError(f"data.domain {list(self.domain)} must contain the target box "
                                          f"[-{TARGET_HALF_EXTENT}, {TARGET_HALF_EXTENT}]³")
        self.num_workers = num_workers
        self.stream_kw = {"points_per_step": points_per_step, "surface_points_per_step": surface_points_per_step,
                          "domain": self.domain, "boundary_weighted_fraction": boundary_weighted_fraction,
                          "boundary_sigma": boundary_sigma, "surface_eps": surface_eps, "seed": seed,
                          "near_surface_fraction": near_surface_fraction, "near_surface_radius": near_surface_radius,
                          "surface_bend_fraction": surface_bend_fraction}

    def train_dataloader(self) -> DataLoader:
        start = self.trainer.global_step if self.trainer is not None else 0  # restored before this call
        stream = ReconstructionStream(self.target, start=start, **self.stream_kw)
        return DataLoader(stream, batch_size=None, num_workers=self.num_workers,
                          persistent_workers=self.num_workers > 0)


class BodyPartData(ReconstructionData):
    """One part of one prepared body (``python -m data_prep --config-name body``): mesh ``body`` of category
    ``category`` (e.g. ``hands_L``) under ``root``; every other argument as `ReconstructionData`. ``index``, when
    given, must equal ``body`` (it is the same number: the stitching sweep names it ``data.body``)."""

    def __init__(self, body: int = _B.body, index: int | None = None, category: str | None = _B.category,
                 **kwargs):
        if isinstance(body, bool) or not isinstance(body, int) or body < 0:
            raise ReconstructionDataError(f"data.body={body!r}: a body is a mesh index, an integer >= 0")
        if index is not None and index != body:
            raise ReconstructionDataError(f"data.index={index} and data.body={body} name different bodies; set "
                                          "data.body only")
        self.body = body
        super().__init__(index=body, category=category, **kwargs)
