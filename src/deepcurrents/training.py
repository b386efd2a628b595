"""Build every part of a run from its Hydra config and train it (the one training entry of all applications)."""

from __future__ import annotations

import difflib
import inspect
import logging
from contextlib import contextmanager
from pathlib import Path

import hydra
import pytorch_lightning as pl
import torch
from omegaconf import DictConfig, ListConfig, OmegaConf

import deepcurrents.resolvers  # noqa: F401  (registers ${run_group:...} of conf/logger/wandb.yaml, ${loops_of:...})
from deepcurrents.checkpoint import CheckpointError, check_resume, load_checkpoint
from deepcurrents.cli import user_error_in
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.errors import ConfigError
from deepcurrents.evaluation import checked_settings
from deepcurrents.models.field import describe_precision
from deepcurrents.systems.current_module import CurrentModule
from deepcurrents.systems.safety import AtomicCheckpointIO
from deepcurrents.utils.atomic import write_metrics_json, write_text_atomic
from deepcurrents.utils.memory import points_per_training_step, require_memory, training_step_bytes
from deepcurrents.validation import network_sizes, validate_run_config

log = logging.getLogger(__name__)


def _instantiate_dict(group: DictConfig | None) -> list:
    """A config group holding several named `_target_` entries (callbacks, loggers) → list of objects."""
    if not group:
        return []
    return [hydra.utils.instantiate(c) for c in group.values() if c is not None and "_target_" in c]


# Keys of an instantiated node that Hydra reads itself.
HYDRA_KEYS = ("_target_", "_partial_", "_recursive_", "_convert_", "_args_")


def check_arguments(node, path: str) -> None:
    """Every key of each `_target_` node under `node` is an argument its target takes (a typo such as
    `+trainer.max_stepz=3` is refused naming the key and the nearest argument, not raised by the constructor)."""
    if isinstance(node, DictConfig):
        target = node.get("_target_")
        if isinstance(target, str):
            try:
                params = inspect.signature(hydra.utils.get_object(target)).parameters
            except (ImportError, AttributeError, ValueError, TypeError):
                params = None  # a target that cannot be found is Hydra's error when it is instantiated
            if params is not None and not any(p.kind is p.VAR_KEYWORD for p in params.values()):
                for key in node:
                    if key not in HYDRA_KEYS and key not in params:
                        near = difflib.get_close_matches(str(key), list(params), n=1)
                        hint = f"; did you mean {path}.{near[0]}?" if near else ""
                        raise ConfigError(f"{path}.{key}: {target} takes no argument {key!r}{hint}")
        for key in node:
            if not OmegaConf.is_interpolation(node, key):  # another group's node: checked in its own place
                check_arguments(node[key], f"{path}.{key}")
    elif isinstance(node, ListConfig):
        for i, item in enumerate(node):
            check_arguments(item, f"{path}[{i}]")


def build(cfg: DictConfig):
    """(datamodule, module, trainer) from a composed config."""
    validate_run_config(cfg)
    for group in ("data", "model", "objective", "optimizer", "scheduler", "trainer", "callbacks", "logger"):
        check_arguments(cfg.get(group), group)
    torch.set_float32_matmul_precision(cfg.get("matmul_precision", "highest"))
    if cfg.get("num_threads"):  # one process per core when several share a small machine (sweeps, CI)
        torch.set_num_threads(int(cfg.num_threads))
    datamodule = hydra.utils.instantiate(cfg.data)
    checked_settings(datamodule, MeshSettings.from_config(cfg.get("mesh")), cfg.get("eval"))  # e.g. held-out indices
    field = hydra.utils.instantiate(cfg.model)
    if getattr(field, "needs_frame_template", False):  # model.frame=loops: the category's mean loops
        field.set_frame_template(datamodule.frame_template())
    if cfg.model.get("precision") == "auto":
        device = "cuda" if cfg.trainer.get("accelerator") in ("gpu", "cuda", "auto") and torch.cuda.is_available() \
            else "cpu"
        log.info(describe_precision("auto", torch.device(device)))
    points = points_per_training_step(cfg.data)
    require_memory(training_step_bytes(points, field),
                   f"a training step on {points[0]} points (+ {points[1]} surface-loss evaluations)",
                   "lower the points per step (data.points_per_step / points_per_shape, surface points, "
                   f"shapes_per_batch) or the network ({network_sizes(cfg)})")
    objective = hydra.utils.instantiate(cfg.objective)
    module = CurrentModule(
        field=field,
        objective=objective,
        optimizer=hydra.utils.instantiate(cfg.optimizer),
        scheduler=hydra.utils.instantiate(cfg.scheduler) if cfg.get("scheduler") else None,
        loss_weights=dict(cfg.get("loss_weights") or {}),
        run_config=OmegaConf.to_container(cfg, resolve=True),
    )
    callbacks = _instantiate_dict(cfg.get("callbacks"))
    loggers = _instantiate_dict(cfg.get("logger"))
    if not loggers:  # Lightning refuses a learning-rate monitor without a logger (logger=none)
        callbacks = [c for c in callbacks if not isinstance(c, pl.callbacks.LearningRateMonitor)]
    if not cfg.trainer.get("enable_progress_bar", True):  # ... and a progress bar when bars are off
        callbacks = [c for c in callbacks if not isinstance(c, pl.callbacks.ProgressBar)]
    trainer = hydra.utils.instantiate(cfg.trainer, callbacks=callbacks, logger=loggers or False,
                                      plugins=[AtomicCheckpointIO()])
    return datamodule, module, trainer


def check_weights_fit(ckpt: dict, module, path) -> None:
    """The saved tensors and this run's module's are the same names with the same shapes (else `CheckpointError`)."""
    check_shapes_fit(module.state_dict(), ckpt["state_dict"], path)


def check_shapes_fit(mine: dict, saved: dict, path) -> None:
    """Two state dicts hold the same tensor names with the same shapes (else `CheckpointError` naming one)."""
    for k in sorted(set(mine) | set(saved)):
        have = tuple(mine[k].shape) if k in mine else "no such tensor"
        had = tuple(saved[k].shape) if k in saved else "no such tensor"
        if have != had:
            raise CheckpointError(f"{path}: its {k} has shape {had}, this run's network has {have}; a checkpoint "
                                  "resumes only the network it was trained with")


def warm_start(module, path) -> None:
    """Load the network weights of checkpoint `path` into `module.field` (its optimizer state, schedule and step
    count are not used: training starts at step 0 from these weights). `CheckpointError` if they do not fit."""

    ckpt = load_checkpoint(path)
    mine = {k: v for k, v in module.state_dict().items() if k.startswith("field.")}
    saved = {k: v for k, v in ckpt["state_dict"].items() if k.startswith("field.")}
    check_shapes_fit(mine, saved, path)
    module.field.load_state_dict({k[len("field."):]: v for k, v in saved.items()})
    log.info("warm start: network weights from %s", path)


def resume_checkpoint(cfg: DictConfig) -> str | None:
    """`ckpt_path` if given; with `resume=true`, the last checkpoint in this run's output folder if any."""
    if cfg.get("ckpt_path"):
        return str(cfg.ckpt_path)
    last = Path(cfg.paths.output_dir) / "checkpoints" / "last.ckpt"
    return str(last) if cfg.get("resume") and last.is_file() else None


def starting_point(cfg: DictConfig, module) -> str | None:
    """The checkpoint the run resumes from (its kind checked against this run's), or None; `init_from`'s weights
    loaded into `module` for a warm start."""
    ckpt_path = resume_checkpoint(cfg)
    if cfg.get("init_from"):
        if ckpt_path:
            raise ConfigError(f"init_from={cfg.init_from} and a resumed checkpoint ({ckpt_path}): a run either "
                              "resumes (ckpt_path, resume) or starts from other weights (init_from), not both")
        warm_start(module, cfg.init_from)
    if ckpt_path:
        check_weights_fit(check_resume(ckpt_path, module.run_config, bool(cfg.get("resume_anyway"))), module,
                          ckpt_path)
        log.info("resuming from %s", ckpt_path)
    return ckpt_path


@contextmanager
def before_start():
    """The project's errors raised inside (also when Hydra's instantiation wraps them) are marked `before_start`:
    nothing of the run's own is written yet."""
    try:
        yield
    except Exception as e:
        err = user_error_in(e)
        if err is not None:
            err.before_start = True
        raise


def train(cfg: DictConfig) -> dict:
    """Train, export the surface, and return the final metrics (also written to metrics.json)."""
    out = Path(cfg.paths.output_dir)
    try:
        with before_start():  # the config, the data, the network and the starting point: checked before a write
            validate_run_config(cfg)
            pl.seed_everything(cfg.seed, workers=True)
            datamodule, module, trainer = build(cfg)
            ckpt_path = starting_point(cfg, module)
    except Exception:
        if _in_multirun():  # a sweep keeps each failed job's folder: its config beside its error.txt
            write_run_config(cfg, out)
        raise
    write_run_config(cfg, out)
    log.info("f_θ has %d trainable parameters; output in %s",
             sum(p.numel() for p in module.parameters() if p.requires_grad), out)
    trainer.fit(module, datamodule=datamodule, ckpt_path=ckpt_path)
    if trainer.checkpoint_callback is not None:  # `last.ckpt` is the final state, not the last multiple of n
        trainer.save_checkpoint(Path(trainer.checkpoint_callback.dirpath) / "last.ckpt", weights_only=False)  # full: resumable
    metrics = {k: float(v) for k, v in trainer.callback_metrics.items() if v.numel() == 1}
    for cb in trainer.callbacks:
        metrics.update(getattr(cb, "metrics", {}) or {})
    write_metrics_json(out / "metrics.json", metrics)
    for lg in trainer.loggers:
        lg.finalize("success")
    return metrics


def write_run_config(cfg: DictConfig, out: Path) -> None:
    """<out>/config.yaml, the resolved config (what marks a run folder for the results collector)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "error.txt").unlink(missing_ok=True)  # an earlier failure of this folder's run, now resumed
    write_text_atomic(out / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))


def _in_multirun() -> bool:
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN
    except Exception:  # noqa: BLE001 - outside a Hydra app: not a sweep
        return False


def optimized_value(cfg: DictConfig, metrics: dict, in_sweep: bool | None = None) -> float | None:
    """metrics[cfg.optimized_metric] (None when no metric is named). A name the run did not report is an error
    listing the ones it did inside a sweep (so a sweeper does not optimise a missing value); in a plain run, whose
    work is done by now, it is a warning."""
    name = cfg.get("optimized_metric")
    if not name:
        return None
    if name not in metrics:
        msg = f"optimized_metric={name!r} is not among this run's metrics: {', '.join(sorted(metrics))}"
        if _in_multirun() if in_sweep is None else in_sweep:
            raise ConfigError(msg)
        log.warning("%s (only a sweep needs it)", msg)
        return None
    return metrics[name]


def train_for_sweep(cfg: DictConfig) -> float | None:
    """`train`, then the value of `optimized_metric` (the Hydra entry point returns it to the sweeper)."""
    return optimized_value(cfg, train(cfg))
