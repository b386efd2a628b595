"""Data for shape spaces (§5.3): batches of augmented training meshes of one prepared category.

A batch (Bt = shapes_per_batch meshes, N = points_per_shape, M = surface_points_per_shape) has the keys of
single-surface reconstruction (`deepcurrents.data.reconstruction`), stacked over meshes, each computed on
that mesh's *augmented* geometry, plus what the conditioned field reads:

    points, metric_normals (Bt, N, 3), metric_weights (Bt, N)      the current loss, metric of eq. 22-23
    surface_points, surface_normals (Bt, M, 3), surface_eps (Bt, M) the surface loss (eq. 24)
    segments        (Bt, S, 2, 3)   the augmented loops (α; padded with zero-length segments)
    loops           list of L tensors (Bt, b_i, 3): the augmented loops (the boundary encoders' input)
    shape_index     (Bt,) long: which identity code

With ``interpolant_points`` P > 0 (the interpolant regulariser, `deepcurrents.objectives.ShapeSpaceObjective`)
each item also names a random convex combination of itself and another item of the batch:

    mix_partner     (Bt,) long: the other item (a position in the batch, never the item itself when Bt > 1)
    mix_weight      (Bt,) λ ~ U[0, 1]: code and loops (1 − λ)·item + λ·partner
    mix_points      (Bt, P, 3) uniform in U: where the interpolant's Euclidean mass is sampled

The samples of step k depend on (seed, k) only (`deepcurrents.data.sampling.step_generator`), as in the other
applications; with W DataLoader workers, worker i produces steps start + i, start + i + W, ..., so the
augmentation runs in the workers while the main process trains. Under DDP with R processes, process r draws
step k from stream index k·R + r: every process gets its own meshes and points, and R = 1 is the plain stream.
"""

from __future__ import annotations

import logging

import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader

from deepcurrents.config.data import DEFAULT_MAX_EXTENT
from deepcurrents.config.data import ShapeSpaceData as ShapeSpaceSettings
from deepcurrents.data.augmentation import AugmentParams, augment_vertices, draw_params
from deepcurrents.data.prepared import PreparedCategory
from deepcurrents.data.reconstruction import ReconstructionStream, TargetSurface
from deepcurrents.data.sampling import StepStream, step_generator, uniform_box
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.biot_savart import pad_segments
from deepcurrents.geometry.mesh_ops import face_normals

log = logging.getLogger(__name__)
# The defaults of a shape space's data (config.data: each written there once).
_D = ShapeSpaceSettings()


class ShapeSpaceDataError(ConfigError):
    """A shape-space data setting that does not fit the prepared category."""


def target_of(item: dict, vertices: torch.Tensor | None = None, name: str | None = None) -> TargetSurface:
    """A prepared item (or its augmented vertices) as a `TargetSurface` with face normals recomputed."""
    v = (item["vertices"] if vertices is None else vertices).to(torch.float64)
    f = item["faces"]
    fn = torch.from_numpy(face_normals(v.numpy(), f.numpy())).float()
    return TargetSurface(name or str(item["name"]), v.float(), f.long(), fn, [lp.long() for lp in item["loops"]])


class ShapeSpaceStream(StepStream):
    """Endless batches of augmented meshes (see the module docstring), one per training step from `start`.

    Args:
        items: the training meshes (prepared items); shapes: their indices among the codes.
        shapes_per_batch: meshes per step, drawn without replacement (with replacement if there are fewer).
        augment: whether to augment (off: the meshes as prepared). aug_kw: `draw_params` ranges + max_extent.
        sample_kw: `ReconstructionStream`'s sampling settings (points per shape, weights, ε).
    """

    def __init__(self, items: list[dict], shapes_per_batch: int, sample_kw: dict, augment: bool = True,
                 aug_kw: dict | None = None, seed: int = 0, start: int = 0, rank: int = 0, world_size: int = 1,
                 interpolant_points: int = 0, interpolant_start_step: int = 0):
        self.items, self.bt, self.sample_kw = items, shapes_per_batch, sample_kw
        self.interpolant_points, self.interpolant_start_step = int(interpolant_points), int(interpolant_start_step)
        self.rank, self.world_size = rank, world_size
        self.augment, self.aug_kw = augment, dict(aug_kw or {})
        self.seed, self.start = seed, start

    def augmented(self, i: int, generator: torch.Generator) -> TargetSurface:
        item = self.items[i]
        if not self.augment and "harmonic_weights" not in item:  # a user's mesh (fitted as given)
            return target_of(item)
        params = AugmentParams.identity(len(item["loops"]))
        kw = dict(self.aug_kw)
        max_extent = kw.pop("max_extent", DEFAULT_MAX_EXTENT)
        if self.augment:
            params = draw_params(len(item["loops"]), generator, **kw)
        v = augment_vertices(item["vertices"], item["loops"], item["harmonic_weights"], params, max_extent)
        return target_of(item, v)

    def sample(self, generator: torch.Generator, step: int | None = None) -> dict:
        """The batch drawn with `generator`; the interpolant keys from `interpolant_start_step` on (a `step` of
        None, outside the training stream, counts as past it)."""
        n = len(self.items)
        if self.bt <= n:
            pick = torch.randperm(n, generator=generator)[: self.bt]
        else:
            pick = torch.randint(n, (self.bt,), generator=generator)
        parts, loops = [], []
        for i in pick.tolist():
            t = self.augmented(i, generator)
            parts.append(ReconstructionStream(t, **self.sample_kw).sample(generator))
            own = self.items[i].get("encoder_loops")  # a user's mesh: its loops resampled (deepcurrents.user_mesh)
            loops.append(list(own) if own is not None and not self.augment else [t.vertices[lp] for lp in t.loops])
        batch = {k: torch.cat([p[k] for p in parts]) for k in parts[0] if k != "segments"}
        batch["segments"] = pad_segments([p["segments"][0] for p in parts])
        batch["loops"] = [torch.stack([lp[k] for lp in loops]) for k in range(len(loops[0]))]
        batch["shape_index"] = pick
        if self.interpolant_points > 0 and (step is None or step >= self.interpolant_start_step):
            batch.update(self.interpolants(len(pick), generator))
        return batch

    def interpolants(self, bt: int, generator: torch.Generator) -> dict:
        """The mix_* keys of the module docstring for a batch of `bt` items."""
        shift = 1 + torch.randint(max(bt - 1, 1), (bt,), generator=generator)  # 1 … bt−1: another item
        partner = (torch.arange(bt) + shift) % bt if bt > 1 else torch.zeros(1, dtype=torch.long)
        lo, hi = self.sample_kw.get("domain", (-1.0, 1.0))
        points = uniform_box(self.interpolant_points, lo, hi, generator=generator, batch=bt)
        return {"mix_partner": partner, "mix_weight": torch.rand(bt, generator=generator), "mix_points": points}

    def generator_of(self, step: int) -> torch.Generator:
        return step_generator(self.seed, step * self.world_size + self.rank)  # DDP ranks: disjoint streams

    def draw(self, generator: torch.Generator, step: int) -> dict:
        return self.sample(generator, step)


class ShapeSpaceData(pl.LightningDataModule):
    """The first `num_shapes` meshes of a prepared category, augmented on the fly (§5.3).

    Args:
        root, category: the prepared category (``data/prepared/<category>``).
        num_shapes: training meshes (indices 0 … num_shapes−1, one identity code each); the rest are held out.
        num_loops: boundary loops per mesh the model is built for; must match the category.
        shapes_per_batch: meshes per step (paper: 8). points_per_shape, surface_points_per_shape: N, M (paper: 4000).
        domain, boundary_weighted_fraction, boundary_sigma, surface_eps: as `ReconstructionData`.
        augment: on/off; rotation_deg, loop_scale, shift: §5.3's ranges; max_extent: keep |x|∞ below this.
        mesh_bounds: the box the current is meshed over (the prepared frame); its evaluation settings are the
            run's `eval:` (`deepcurrents.config.evaluation.ShapeSpaceEval`).
        seed, num_workers: sample stream seed; DataLoader workers doing the augmentation (0: main process).
        near_surface_fraction, near_surface_radius: importance sampling of the current loss around each
            augmented mesh (`deepcurrents.data.importance`, occupancy from area samples); 0: the paper's uniform.
        interpolant_points: P > 0 adds the interpolant keys (see the module docstring) for the interpolant
            regulariser of `ShapeSpaceObjective`; 0 (the paper): none. interpolant_start_step: the first step that
            carries them (the data terms first form the training shapes' sheets: from step 0 the regulariser
            wins and every shape collapses onto the minimal surface of its loops, measured on hands).
    """

    def __init__(self, root: str = "data/prepared", category: str = _D.category, num_shapes: int = _D.num_shapes,
                 num_loops: int = 1, shapes_per_batch: int = _D.shapes_per_batch,
                 points_per_shape: int = _D.points_per_shape, surface_points_per_shape: int = _D.surface_points_per_shape,
                 domain=_D.domain, boundary_weighted_fraction: float = _D.boundary_weighted_fraction,
                 boundary_sigma: float = _D.boundary_sigma, surface_eps=_D.surface_eps, augment: bool = _D.augment,
                 rotation_deg: float = _D.rotation_deg, loop_scale=_D.loop_scale, shift: float = _D.shift,
                 max_extent: float = _D.max_extent, mesh_bounds=_D.mesh_bounds, seed: int = 0,
                 num_workers: int = _D.num_workers, near_surface_fraction: float = _D.near_surface_fraction,
                 near_surface_radius: float = _D.near_surface_radius, interpolant_points: int = _D.interpolant_points,
                 interpolant_start_step: int = _D.interpolant_start_step):
        super().__init__()
        self.category = PreparedCategory(root, category, in_memory=False)
        if not 1 <= num_shapes <= len(self.category):
            raise ShapeSpaceDataError(f"data.num_shapes={num_shapes}: category {category} has {len(self.category)} "
                                      f"meshes (need 1 <= num_shapes <= {len(self.category)})")
        if num_loops != self.category.n_loops:
            raise ShapeSpaceDataError(f"data.num_loops={num_loops} but every mesh of {category} has "
                                      f"{self.category.n_loops} boundary loops (set data.num_loops="
                                      f"{self.category.n_loops})")
        if interpolant_points < 0:
            raise ShapeSpaceDataError(f"data.interpolant_points={interpolant_points}: must be >= 0 (0: off)")
        if interpolant_start_step < 0:
            raise ShapeSpaceDataError(f"data.interpolant_start_step={interpolant_start_step}: must be >= 0")
        self.interpolant_points, self.interpolant_start_step = int(interpolant_points), int(interpolant_start_step)
        self.category_name, self.num_shapes, self.num_loops = category, num_shapes, num_loops
        self.items = [self.category[i] for i in range(num_shapes)]
        self.shapes_per_batch, self.augment = shapes_per_batch, augment
        self.aug_kw = {"rotation_deg": rotation_deg, "loop_scale": tuple(loop_scale), "shift": shift,
                       "max_extent": max_extent}
        self.sample_kw = {"points_per_step": points_per_shape, "surface_points_per_step": surface_points_per_shape,
                          "domain": tuple(domain), "boundary_weighted_fraction": boundary_weighted_fraction,
                          "boundary_sigma": boundary_sigma, "surface_eps": tuple(surface_eps)}
        if near_surface_fraction > 0:  # the occupancy of every augmented mesh from area samples (~10 ms)
            self.sample_kw.update(near_surface_fraction=near_surface_fraction, near_surface_radius=near_surface_radius,
                                  near_surface_occupancy="samples")
        self.mesh_bounds = tuple(mesh_bounds)
        self.seed, self.num_workers = seed, num_workers

    def frame_template(self) -> torch.Tensor:
        """The training meshes' mean loops (n, 3), loops concatenated in order (every mesh of a prepared category
        numbers its loops' vertices alike): what a field with model.frame=loops aligns each shape's loops to."""
        loops = [item["vertices"][item["loop_vertices"]].to(torch.float64) for item in self.items]
        sizes = {len(lp) for lp in loops}
        if len(sizes) != 1:
            raise ShapeSpaceDataError(f"the training meshes of {self.category_name} have loops of {sorted(sizes)} "
                                      "vertices in all; model.frame=loops needs corresponding loops")
        return torch.stack(loops).mean(0).float()

    def stream(self, start: int = 0, rank: int = 0, world_size: int = 1) -> ShapeSpaceStream:
        return ShapeSpaceStream(self.items, self.shapes_per_batch, self.sample_kw, self.augment, self.aug_kw,
                                self.seed, start, rank, world_size, self.interpolant_points,
                                self.interpolant_start_step)

    def train_dataloader(self) -> DataLoader:
        t = self.trainer
        start = t.global_step if t is not None else 0  # restored before this call
        rank, world = (t.global_rank, t.world_size) if t is not None else (0, 1)
        return DataLoader(self.stream(start, rank, world), batch_size=None, num_workers=self.num_workers,
                          persistent_workers=self.num_workers > 0)
