"""Lightning callbacks of the framework."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import pytorch_lightning as pl

from deepcurrents.config.mesh import MeshSettings
from deepcurrents.errors import DeepCurrentsError
from deepcurrents.evaluation import evaluate_run
from deepcurrents.utils.atomic import strict_json_metrics, write_json_atomic
from deepcurrents.validation import budget_seconds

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
    `trainer.max_steps` (the samplers draw fresh points each step), so "Epoch 0/-2" said nothing.

    With a time budget (`budget.train_seconds`) the bar counts training seconds towards it instead, so that its
    remaining time is the budget's; the step stands beside it. Where `max_steps` would end the run first, the bar
    runs at whichever of the two is further along."""

    @staticmethod
    def _budget_clock(trainer):
        return next((cb for cb in trainer.callbacks if isinstance(cb, TrainingClock) and cb.budget), None)

    def on_train_epoch_start(self, trainer, *args) -> None:
        super().on_train_epoch_start(trainer, *args)
        clock = self._budget_clock(trainer)
        steps = f"max {trainer.max_steps}" if trainer.max_steps and trainer.max_steps > 0 else ""
        seconds = "" if clock is None else f"{clock.budget:g} s of training"
        limit = f"{steps} or {seconds}, whichever first" if steps and seconds else (steps or seconds or "no limit")
        bar = self.train_progress_bar
        if clock is not None:
            bar.set_description(f"train seconds ({limit})")
            bar.total, bar.unit = math.ceil(clock.budget), "s"
            bar.initial = bar.n = self._seconds(clock, trainer)
            bar.refresh()
        else:
            bar.set_description(f"train steps ({limit})")

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx: int) -> None:
        clock = self._budget_clock(trainer)
        bar = self.train_progress_bar
        if clock is None or bar is None:
            return super().on_train_batch_end(trainer, pl_module, outputs, batch, batch_idx)
        if self._should_update(batch_idx + 1, None):
            self._show_budget(clock, trainer, pl_module)

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        clock = self._budget_clock(trainer)
        if clock is not None and self.train_progress_bar is not None and not self.train_progress_bar.disable:
            self._show_budget(clock, trainer, pl_module)  # the last steps' seconds
            if self._leave:
                self.train_progress_bar.close()
            return
        super().on_train_epoch_end(trainer, pl_module)

    def _show_budget(self, clock, trainer, pl_module) -> None:
        """The bar at the run's training seconds, the step and the logged metrics beside."""
        self.train_progress_bar.n = self._seconds(clock, trainer)
        self.train_progress_bar.set_postfix({"step": trainer.global_step, **self.get_metrics(trainer, pl_module)})

    @staticmethod
    def _seconds(clock, trainer) -> float:
        """The bar's position: training seconds (to 0.1 s) towards the budget, never past it."""
        return min(float(math.ceil(clock.budget)), round(budget_progress(clock, trainer), 1))


def budget_progress(clock: TrainingClock, trainer) -> float:
    """A budgeted run's progress in training seconds: its clock's, or the steps' share of `max_steps` in seconds
    of the budget where that is further along (the run ends at whichever comes first)."""
    seconds = clock.training_seconds_so_far()
    if trainer.max_steps and trainer.max_steps > 0:
        seconds = max(seconds, clock.budget * trainer.global_step / trainer.max_steps)
    return seconds


class SurfaceExport(pl.Callback):
    """At the end of training (and every `every_n_steps` if > 0) mesh the current and write a PNG of it.

    The evaluator of the datamodule's application (`deepcurrents.evaluation.evaluate_run`: minimal surfaces
    compare with an exact solution where one is known, reconstruction with the target mesh, ...) meshes it with
    the meshing settings `mesh` (a mapping of `MeshSettings`' fields: the run's `mesh:` config) and the run's
    `eval:` settings `evaluation` (None: the application's defaults). Writes <out_dir>/surface[_step<k>]/{mesh.ply, surface.png,
    metrics.json}; logs the metrics.
    """

    def __init__(self, out_dir: str, every_n_steps: int = 0, mesh=None, evaluation=None):
        self.out_dir = Path(out_dir)
        self.mesh = MeshSettings.from_config(mesh)
        self.evaluation = None if evaluation is None else dict(evaluation)
        self.every_n_steps = every_n_steps
        self.metrics: dict = {}

    def _export(self, trainer, pl_module, name: str) -> dict:
        metrics = evaluate_run(trainer.datamodule, pl_module.field, self.out_dir / name,
                               title=f"step {trainer.global_step}", mesh=self.mesh, evaluation=self.evaluation)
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


class TrainingClock(pl.Callback):
    """Wall-clock of training alone, a training-time budget, and the surface evaluated at fixed training times.

    Training time counts from the start of fitting, less the time spent in this callback's evaluations (the
    time-to-quality curve's x axis); it includes everything else a step costs (data, other callbacks such as
    checkpoints and `SurfaceExport`'s every-n-steps exports) and, on CUDA, is read after a synchronize. With
    `eval_at_seconds`, the application's evaluator (`deepcurrents.evaluation`) runs once at the first step past each of those times (one
    evaluation if a step passes several), into `<out_dir>/quality/t<seconds>s/` (mesh and picture); each point
    (step, training seconds, evaluation seconds, metrics; null where a metric is not finite, and an `error`
    where no surface could be extracted) is appended to `<out_dir>/quality_curve.json` as it is measured. With
    `train_seconds`, training stops at the first step past that time, after a last evaluation into
    `<out_dir>/surface_budget/` when evaluations were asked for. Both null: the clock only reports
    `train_seconds` and `steps_per_second` to metrics.json. The clock, the curve and the budget's state are
    saved in checkpoints: a resumed run continues them. Under DDP rank 0's clock decides and rank 0 evaluates.

    Args:
        out_dir: the run's output folder.
        train_seconds: budget of training time (> 0), or None (max_steps alone decides).
        eval_at_seconds: increasing training times (> 0) at which to evaluate.
        mesh: the meshing of each evaluation (a mapping of `MeshSettings`' fields, the run's `mesh:`; missing
            ones: its defaults). evaluation: the run's `eval:` (None: the application's defaults).
    """

    def __init__(self, out_dir: str, train_seconds: float | None = None, eval_at_seconds=(), mesh=None,
                 evaluation=None):
        train_seconds, times = budget_seconds(train_seconds, eval_at_seconds)
        self.out_dir = Path(out_dir)
        self.budget = None if train_seconds is None else float(train_seconds)
        self.eval_at = times
        self.mesh = MeshSettings.from_config(mesh)
        self.evaluation = None if evaluation is None else dict(evaluation)
        self.curve: list[dict] = []
        self.metrics: dict = {}
        self.stopped = False  # the budget has ended training (a resumed run does not train on)
        self._t0 = self._eval_s = self._offset = self._last_t = 0.0
        self._next = self._steps0 = 0

    # ------------------------------------------------------------------ the clock

    def training_seconds(self, trainer=None) -> float:
        import time

        import torch

        if trainer is not None and trainer.strategy.root_device.type == "cuda":
            torch.cuda.synchronize(trainer.strategy.root_device)  # queued kernels belong to the step
        return self._offset + time.perf_counter() - self._t0 - self._eval_s

    def training_seconds_so_far(self) -> float:
        """Training seconds at the last finished step (what a time-horizon lr schedule reads)."""
        return self._last_t

    def state_dict(self) -> dict:
        return {"train_seconds": self._last_t, "next": self._next, "curve": self.curve, "stopped": self.stopped}

    def load_state_dict(self, state: dict) -> None:
        self._offset = float(state["train_seconds"])
        self._next, self.curve, self.stopped = int(state["next"]), list(state["curve"]), bool(state["stopped"])

    def on_train_start(self, trainer, pl_module) -> None:
        import time

        self._t0, self._eval_s, self._steps0 = time.perf_counter(), 0.0, trainer.global_step
        self._last_t = self._offset
        for config in getattr(trainer, "lr_scheduler_configs", ()):  # a schedule with a time horizon reads this clock
            if hasattr(config.scheduler, "training_clock"):
                config.scheduler.training_clock = self
        if self.stopped and self.budget is not None:
            log.info("this run already used its training budget of %.0f s", self.budget)
            trainer.should_stop = True

    def _shared_seconds(self, trainer) -> float:
        """Rank 0's training seconds on every rank (so that all ranks stop at the same step)."""
        t = self.training_seconds(trainer)
        if trainer.world_size > 1:
            t = float(trainer.strategy.broadcast(t, src=0))
        return t

    # ------------------------------------------------------------------ evaluations

    def _evaluate(self, trainer, pl_module, folder: Path) -> None:
        import time

        t_train = self._last_t
        t = time.perf_counter()
        point = {"step": trainer.global_step, "train_seconds": t_train}
        try:
            metrics = evaluate_run(trainer.datamodule, pl_module.field, folder,
                                   title=f"step {trainer.global_step}, {t_train:.0f} s of training", mesh=self.mesh,
                                   evaluation=self.evaluation)

            point.update(strict_json_metrics({k: float(v) for k, v in metrics.items() if isinstance(v, (int, float))}))
        except DeepCurrentsError as e:  # e.g. no level set yet early in training: a point without a surface
            point["error"] = str(e)
            log.warning("no surface at %.0f s of training: %s", t_train, e)
        dt = time.perf_counter() - t
        self._eval_s += dt
        point["eval_seconds"] = dt
        self.curve.append(point)
        import torch

        write_json_atomic(self.out_dir / "quality_curve.json", {"points": self.curve, "budget_s": self.budget,
                                                                 "threads": torch.get_num_threads()})
        log.info("quality at %.0f s of training (step %d, evaluation %.1f s): %s", t_train, trainer.global_step, dt,
                 {k: round(v, 6) for k, v in point.items() if isinstance(v, float) and k != "train_seconds"})

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        t = self._last_t = self._shared_seconds(trainer)
        over_budget = self.budget is not None and not self.stopped and t >= self.budget
        due = False
        while self._next < len(self.eval_at) and t >= self.eval_at[self._next]:
            self._next, due = self._next + 1, True
        if trainer.is_global_zero:
            if over_budget and self.eval_at:  # the budget's evaluation covers a time reached at the end
                self._evaluate(trainer, pl_module, self.out_dir / "surface_budget")
            elif due:
                self._evaluate(trainer, pl_module, self.out_dir / "quality" / f"t{t:.0f}s")
        if over_budget:
            trainer.should_stop = True
            self.stopped = True

    def on_train_end(self, trainer, pl_module) -> None:
        # the clock at the last step: other callbacks' end-of-training exports (run before this) are not training
        t = self._last_t
        steps = trainer.global_step - self._steps0
        if (trainer.is_global_zero and self.eval_at and steps > 0
                and (not self.curve or self.curve[-1]["step"] != trainer.global_step)):
            self._evaluate(trainer, pl_module, self.out_dir / "surface_budget")  # max_steps came before the budget
        elapsed = t - self._offset
        self.metrics = {"train_seconds": t, "steps_per_second": steps / elapsed if elapsed > 0 else 0.0}
