"""Data for shape spaces (§5.3): batches of augmented training meshes of one prepared category.

A batch (Bt = shapes_per_batch meshes, N = points_per_shape, M = surface_points_per_shape) has the keys of
single-surface reconstruction (`deepcurrents.data.reconstruction`), stacked over meshes, each computed on
that mesh's *augmented* geometry, plus what the conditioned field reads:

    points, metric_normals (Bt, N, 3), metric_weights (Bt, N)      the current loss, metric of eq. 22-23
    surface_points, surface_normals (Bt, M, 3), surface_eps (Bt, M) the surface loss (eq. 24)
    segments        (Bt, S, 2, 3)   the augmented loops (α; padded with zero-length segments)
    loops           list of L tensors (Bt, b_i, 3): the augmented loops (the boundary encoders' input)
    shape_index     (Bt,) long: which identity code

The samples of step k depend on (seed, k) only (`deepcurrents.data.minimal.step_generator`), as in the other
applications; with W DataLoader workers, worker i produces steps start + i, start + i + W, ..., so the
augmentation runs in the workers while the main process trains. Under DDP with R processes, process r draws
step k from stream index k·R + r: every process gets its own meshes and points, and R = 1 is the plain stream.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader, IterableDataset, get_worker_info

from deepcurrents.code_fitting import DEFAULT_FIT_LR, DEFAULT_FIT_STEPS, fit_code
from deepcurrents.data.augmentation import (
    DEFAULT_MAX_EXTENT,
    PAPER_LOOP_SCALE,
    PAPER_ROTATION_DEG,
    PAPER_SHIFT,
    AugmentParams,
    augment_vertices,
    draw_params,
)
from deepcurrents.data.minimal import step_generator
from deepcurrents.data.prepared import PreparedCategory
from deepcurrents.data.reconstruction import (
    DEFAULT_MESH_BOUNDS,
    ReconstructionData,
    ReconstructionStream,
    TargetSurface,
    _face_normals,
)
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.biot_savart import pad_segments
from deepcurrents.mesh_comparison import DEFAULT_FSCORE_TAU
from deepcurrents.models.shape_space import FixedCondition
from deepcurrents.objectives import PAPER_SURFACE_EPS_RANGE
from deepcurrents.riemannian_metric import PAPER_BOUNDARY_SIGMA, PAPER_BOUNDARY_WEIGHTED_FRACTION
from deepcurrents.utils.atomic import write_metrics_json

log = logging.getLogger(__name__)

# Points per mesh for the end-of-training Chamfer distances (fewer than single-surface reconstruction's 100k:
# a shape space is evaluated on several meshes).
DEFAULT_EVAL_SAMPLES = 30_000


class ShapeSpaceDataError(ConfigError):
    """A shape-space data setting that does not fit the prepared category."""


def target_of(item: dict, vertices: torch.Tensor | None = None, name: str | None = None) -> TargetSurface:
    """A prepared item (or its augmented vertices) as a `TargetSurface` with face normals recomputed."""
    v = (item["vertices"] if vertices is None else vertices).to(torch.float64)
    f = item["faces"]
    fn = torch.from_numpy(_face_normals(v.numpy(), f.numpy())).float()
    return TargetSurface(name or str(item["name"]), v.float(), f.long(), fn, [lp.long() for lp in item["loops"]])


class ShapeSpaceStream(IterableDataset):
    """Endless batches of augmented meshes (see the module docstring), one per training step from `start`.

    Args:
        items: the training meshes (prepared items); shapes: their indices among the codes.
        shapes_per_batch: meshes per step, drawn without replacement (with replacement if there are fewer).
        augment: whether to augment (off: the meshes as prepared). aug_kw: `draw_params` ranges + max_extent.
        sample_kw: `ReconstructionStream`'s sampling settings (points per shape, weights, ε).
    """

    def __init__(self, items: list[dict], shapes_per_batch: int, sample_kw: dict, augment: bool = True,
                 aug_kw: dict | None = None, seed: int = 0, start: int = 0, rank: int = 0, world_size: int = 1):
        self.items, self.bt, self.sample_kw = items, shapes_per_batch, sample_kw
        self.rank, self.world_size = rank, world_size
        self.augment, self.aug_kw = augment, dict(aug_kw or {})
        self.seed, self.start = seed, start

    def augmented(self, i: int, generator: torch.Generator) -> TargetSurface:
        item = self.items[i]
        params = AugmentParams.identity(len(item["loops"]))
        kw = dict(self.aug_kw)
        max_extent = kw.pop("max_extent", DEFAULT_MAX_EXTENT)
        if self.augment:
            params = draw_params(len(item["loops"]), generator, **kw)
        v = augment_vertices(item["vertices"], item["loops"], item["harmonic_weights"], params, max_extent)
        return target_of(item, v)

    def sample(self, generator: torch.Generator) -> dict:
        n = len(self.items)
        if self.bt <= n:
            pick = torch.randperm(n, generator=generator)[: self.bt]
        else:
            pick = torch.randint(n, (self.bt,), generator=generator)
        parts, loops = [], []
        for i in pick.tolist():
            t = self.augmented(i, generator)
            parts.append(ReconstructionStream(t, **self.sample_kw).sample(generator))
            loops.append([t.vertices[lp] for lp in t.loops])
        batch = {k: torch.cat([p[k] for p in parts]) for k in parts[0] if k != "segments"}
        batch["segments"] = pad_segments([p["segments"][0] for p in parts])
        batch["loops"] = [torch.stack([lp[k] for lp in loops]) for k in range(len(loops[0]))]
        batch["shape_index"] = pick
        return batch

    def __iter__(self):
        info = get_worker_info()
        step, stride = (self.start, 1) if info is None else (self.start + info.id, info.num_workers)
        while True:
            yield self.sample(step_generator(self.seed, step * self.world_size + self.rank))
            step += stride


class _OneShape:
    """What `ReconstructionData.evaluate` reads from its datamodule, for one mesh of the shape space: its
    evaluation is reused as is (meshing, orientation, Chamfer / F-score / boundary error, comparison.png)."""

    evaluate = ReconstructionData.evaluate

    def __init__(self, target: TargetSurface, mesh_bounds, eval_samples: int, fscore_tau: float):
        self.target, self.mesh_bounds = target, tuple(mesh_bounds)
        self.eval_samples, self.fscore_tau = eval_samples, fscore_tau


class ShapeSpaceData(pl.LightningDataModule):
    """The first `num_shapes` meshes of a prepared category, augmented on the fly (§5.3).

    Args:
        root, category: the prepared category (``data/prepared/<category>``).
        num_shapes: training meshes (indices 0 … num_shapes−1, one identity code each); the rest are held out.
        num_loops: boundary loops per mesh the model is built for; must match the category.
        shapes_per_batch: meshes per step (paper: 8). points_per_shape, surface_points_per_shape: N, M (paper: 4000).
        domain, boundary_weighted_fraction, boundary_sigma, surface_eps: as `ReconstructionData`.
        augment: on/off; rotation_deg, loop_scale, shift: §5.3's ranges; max_extent: keep |x|∞ below this.
        mesh_bounds, eval_samples, fscore_tau: evaluation as `ReconstructionData`.
        eval_shapes: training shapes meshed and compared at the end of training (their own codes, unaugmented).
        heldout_shapes: meshes of the category (>= num_shapes) fitted by code optimisation with the network
            frozen (`deepcurrents.code_fitting`), then meshed and compared; fit_steps, fit_lr: that fit.
        seed, num_workers: sample stream seed; DataLoader workers doing the augmentation (0: main process).
    """

    def __init__(self, root: str = "data/prepared", category: str = "hands", num_shapes: int = 100,
                 num_loops: int = 1, shapes_per_batch: int = 8, points_per_shape: int = 4000,
                 surface_points_per_shape: int = 4000, domain=(-1.0, 1.0),
                 boundary_weighted_fraction: float = PAPER_BOUNDARY_WEIGHTED_FRACTION,
                 boundary_sigma: float = PAPER_BOUNDARY_SIGMA, surface_eps=PAPER_SURFACE_EPS_RANGE,
                 augment: bool = True, rotation_deg: float = PAPER_ROTATION_DEG, loop_scale=PAPER_LOOP_SCALE,
                 shift: float = PAPER_SHIFT, max_extent: float = DEFAULT_MAX_EXTENT,
                 mesh_bounds=DEFAULT_MESH_BOUNDS, eval_samples: int = DEFAULT_EVAL_SAMPLES,
                 fscore_tau: float = DEFAULT_FSCORE_TAU, eval_shapes=(0, 1), heldout_shapes=(),
                 fit_steps: int = DEFAULT_FIT_STEPS, fit_lr: float = DEFAULT_FIT_LR, seed: int = 0,
                 num_workers: int = 0):
        super().__init__()
        self.category = PreparedCategory(root, category, in_memory=False)
        if not 1 <= num_shapes <= len(self.category):
            raise ShapeSpaceDataError(f"data.num_shapes={num_shapes}: category {category} has {len(self.category)} "
                                      f"meshes (need 1 <= num_shapes <= {len(self.category)})")
        if num_loops != self.category.n_loops:
            raise ShapeSpaceDataError(f"data.num_loops={num_loops} but every mesh of {category} has "
                                      f"{self.category.n_loops} boundary loops (set data.num_loops="
                                      f"{self.category.n_loops})")
        bad = [i for i in eval_shapes if not 0 <= int(i) < num_shapes]
        if bad:
            raise ShapeSpaceDataError(f"data.eval_shapes {bad} are not training shapes (0..{num_shapes - 1})")
        bad = [i for i in heldout_shapes if not num_shapes <= int(i) < len(self.category)]
        if bad:
            raise ShapeSpaceDataError(f"data.heldout_shapes {bad} are not held-out meshes of {category} "
                                      f"({num_shapes}..{len(self.category) - 1})")
        self.heldout_shapes, self.fit_steps, self.fit_lr = [int(i) for i in heldout_shapes], fit_steps, fit_lr
        self.category_name, self.num_shapes, self.num_loops = category, num_shapes, num_loops
        self.items = [self.category[i] for i in range(num_shapes)]
        self.shapes_per_batch, self.augment = shapes_per_batch, augment
        self.aug_kw = {"rotation_deg": rotation_deg, "loop_scale": tuple(loop_scale), "shift": shift,
                       "max_extent": max_extent}
        self.sample_kw = {"points_per_step": points_per_shape, "surface_points_per_step": surface_points_per_shape,
                          "domain": tuple(domain), "boundary_weighted_fraction": boundary_weighted_fraction,
                          "boundary_sigma": boundary_sigma, "surface_eps": tuple(surface_eps)}
        self.mesh_bounds, self.eval_samples, self.fscore_tau = tuple(mesh_bounds), eval_samples, fscore_tau
        self.eval_shapes = [int(i) for i in eval_shapes]
        self.seed, self.num_workers = seed, num_workers

    def stream(self, start: int = 0, rank: int = 0, world_size: int = 1) -> ShapeSpaceStream:
        return ShapeSpaceStream(self.items, self.shapes_per_batch, self.sample_kw, self.augment, self.aug_kw,
                                self.seed, start, rank, world_size)

    def train_dataloader(self) -> DataLoader:
        t = self.trainer
        start = t.global_step if t is not None else 0  # restored before this call
        rank, world = (t.global_rank, t.world_size) if t is not None else (0, 1)
        return DataLoader(self.stream(start, rank, world), batch_size=None, num_workers=self.num_workers,
                          persistent_workers=self.num_workers > 0)

    def shape_condition(self, field, index: int) -> torch.Tensor:
        """The condition (1, C) of training shape `index` as prepared (its own code and loops)."""
        item = self.items[index]
        p = next(field.parameters())
        batch = {"shape_index": torch.tensor([index], device=p.device),
                 "loops": [item["vertices"][lp][None].to(p) for lp in item["loops"]]}
        with torch.no_grad():
            return field.encode_condition(batch)

    def compare(self, field, item: dict, condition: torch.Tensor, label: str, out_dir=None, title: str = "",
                **mesh_kw) -> dict:
        """Mesh one shape (condition (1, C)) and compare it with `item` (`ReconstructionData.evaluate`)."""
        target = target_of(item, name=f"{self.category_name}/{item['name']} ({label})")
        one = _OneShape(target, self.mesh_bounds, self.eval_samples, self.fscore_tau)
        return one.evaluate(FixedCondition(field, condition), out_dir, title=title, **mesh_kw)

    def fit_heldout(self, field, index: int, steps: int | None = None, lr: float | None = None):
        """(condition (1, C), loss history) of held-out mesh `index` fitted with the network frozen."""
        item = self.category[index]
        kw = {k: v for k, v in self.sample_kw.items()}
        code, history = fit_code(field, item, kw, steps or self.fit_steps, lr or self.fit_lr, seed=self.seed)
        p = next(field.parameters())
        with torch.no_grad():
            cond = field.condition(code[None], [item["vertices"][lp][None].to(p) for lp in item["loops"]])
        return cond, history

    def evaluate(self, field, out_dir=None, title: str = "", **mesh_kw) -> dict:
        """Mesh `eval_shapes` from their codes (and `heldout_shapes` from fitted codes) and compare each with
        its mesh (`ReconstructionData.evaluate`).

        Writes <out_dir>/shape<i>/ and heldout<i>/ {mesh.ply, comparison.png, metrics.json}; returns per-shape
        metrics as ``shape<i>/<name>``, their means under the plain names, the held-out means under
        ``heldout/<name>``, plus summary.json in out_dir.
        """
        was_training = field.training
        field.eval()
        metrics: dict = {}
        groups = {"": [], "heldout/": []}
        for i in self.eval_shapes:
            sub = None if out_dir is None else Path(out_dir) / f"shape{i}"
            m = self.compare(field, self.items[i], self.shape_condition(field, i), f"code {i}", sub, title, **mesh_kw)
            groups[""].append(m)
            metrics.update({f"shape{i}/{k}": v for k, v in m.items()})
        for i in self.heldout_shapes:
            cond, history = self.fit_heldout(field, i)
            sub = None if out_dir is None else Path(out_dir) / f"heldout{i}"
            m = self.compare(field, self.category[i], cond, f"held out, code fitted in {len(history)} steps", sub,
                             title, **mesh_kw)
            m["fit_loss_first"], m["fit_loss_last"] = history[0], history[-1]
            groups["heldout/"].append(m)
            metrics.update({f"heldout{i}/{k}": v for k, v in m.items()})
        for prefix, ms in groups.items():
            for k in (ms[0] if ms else {}):
                vals = [m[k] for m in ms if isinstance(m.get(k), (int, float))]
                if vals:
                    metrics[prefix + k] = float(np.mean(vals))
        if out_dir is not None:
            Path(out_dir).mkdir(parents=True, exist_ok=True)
            write_metrics_json(Path(out_dir) / "summary.json", metrics)
        field.train(was_training)
        return metrics
