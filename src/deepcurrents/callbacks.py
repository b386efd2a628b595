"""Lightning callbacks of the framework."""

from __future__ import annotations

import logging
from pathlib import Path

import pytorch_lightning as pl

log = logging.getLogger(__name__)

# At most this many meshes of one export go to wandb as 3-D objects (a shape space exports one per shape).
MAX_LOGGED_MESHES = 8


def log_media(loggers, folder: Path, step: int, prefix: str = "surface") -> int:
    """Send the PNGs and meshes an export wrote under `folder` to every wandb logger (others have no media).

    Images go in as `<prefix>/<path under folder>`, meshes (mesh.ply, converted to GLB, which wandb's 3-D
    viewer reads) as 3-D objects. Returns the number of items logged.
    """
    wandb_loggers = [lg for lg in loggers if type(lg).__name__ == "WandbLogger"]
    if not wandb_loggers:
        return 0
    import trimesh
    import wandb

    media = {}
    for png in sorted(folder.rglob("*.png")):
        media[f"{prefix}/{png.relative_to(folder).with_suffix('').as_posix()}"] = wandb.Image(str(png))
    for ply in sorted(folder.rglob("mesh.ply"))[:MAX_LOGGED_MESHES]:
        mesh = trimesh.load(ply, force="mesh")
        if len(mesh.faces) == 0:
            continue
        glb = ply.with_suffix(".glb")
        mesh.export(glb)
        media["/".join([prefix, *ply.parent.relative_to(folder).parts, "mesh"])] = wandb.Object3D(str(glb))
    for lg in wandb_loggers:
        lg.log_metrics(media, step=step)  # as scalars are logged: with "trainer/global_step"
    return len(media)


class StepProgressBar(pl.callbacks.TQDMProgressBar):
    """Lightning's tqdm bar, labelled by steps: every run here is one endless epoch bounded by
    `trainer.max_steps` (the samplers draw fresh points each step), so "Epoch 0/-2" said nothing."""

    def on_train_epoch_start(self, trainer, *args) -> None:
        super().on_train_epoch_start(trainer, *args)
        self.train_progress_bar.set_description(f"train steps (max {trainer.max_steps})")


class SurfaceExport(pl.Callback):
    """At the end of training (and every `every_n_steps` if > 0) mesh the current and write a PNG of it.

    The datamodule knows what its data says about a surface: it provides
    ``evaluate(field, out_dir, title=..., resolution=..., prune_delta=..., trim_outside_boundary=...,
    mass_samples=...) -> dict`` (minimal surfaces compare with an exact solution where one is known,
    reconstruction with the target mesh). Writes <out_dir>/surface[_step<k>]/{mesh.ply, surface.png,
    metrics.json}; logs the metrics.
    """

    def __init__(self, out_dir: str, resolution: int = 128, prune_delta: float = 5e-3,
                 trim_outside_boundary: bool = True, mass_samples: int = 2**18, every_n_steps: int = 0):
        self.out_dir = Path(out_dir)
        self.kw = {"resolution": resolution, "prune_delta": prune_delta,
                   "trim_outside_boundary": trim_outside_boundary, "mass_samples": mass_samples}
        self.every_n_steps = every_n_steps
        self.metrics: dict = {}

    def _export(self, trainer, pl_module, name: str) -> dict:
        metrics = trainer.datamodule.evaluate(pl_module.field, self.out_dir / name,
                                              title=f"step {trainer.global_step}", **self.kw)
        for lg in trainer.loggers:
            lg.log_metrics({f"surface/{k}": v for k, v in metrics.items() if isinstance(v, (int, float))},
                           step=trainer.global_step)
        log_media(trainer.loggers, self.out_dir / name, trainer.global_step)
        log.info("surface at step %d: %s -> %s", trainer.global_step,
                 {k: round(float(v), 6) if isinstance(v, float) else v for k, v in metrics.items()}, self.out_dir / name)
        return metrics

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        step = trainer.global_step
        if self.every_n_steps and step % self.every_n_steps == 0 and step < trainer.max_steps:
            self._export(trainer, pl_module, f"surface_step{step}")

    def on_train_end(self, trainer, pl_module):
        if trainer.is_global_zero:
            self.metrics = self._export(trainer, pl_module, "surface")
