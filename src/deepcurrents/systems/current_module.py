"""One LightningModule for every application: a field, an objective, an optimiser and a schedule."""

from __future__ import annotations

from collections.abc import Callable

import pytorch_lightning as pl
import torch
from torch import nn

from deepcurrents.systems.safety import NonFiniteGuard, all_finite, is_finite_scalar, nonfinite_entries


class CurrentModule(pl.LightningModule):
    """Trains f_θ (and any codes/encoders the field owns) by SGD on a weighted sum of loss terms.

    Args:
        field: the network (a `NeuralField`, or a conditioned field owning latent codes and encoders).
        objective: callable (field, batch) → {name: scalar}; see `deepcurrents.objectives`.
        optimizer: partial taking `params` (Hydra `_partial_: true`), e.g. Adam(lr=5e-4).
        scheduler: partial taking `optimizer`, stepped every training step, or None.
        loss_weights: weight per term name (missing names weigh 1).
        run_config: the full resolved run config, written into every checkpoint under "config".
        max_consecutive_nonfinite: a step with a non-finite loss or gradient is skipped (and counted in
            `train/skipped_steps`); this many in a row stop the run, naming the last good checkpoint.
    """

    def __init__(self, field: nn.Module, objective: Callable, optimizer: Callable,
                 scheduler: Callable | None = None, loss_weights: dict | None = None,
                 run_config: dict | None = None, max_consecutive_nonfinite: int = 20):
        super().__init__()
        self.field = field
        self.objective = objective
        self._optimizer, self._scheduler = optimizer, scheduler
        self.loss_weights = dict(loss_weights or {})
        self.run_config = run_config
        self.guard = NonFiniteGuard(max_consecutive_nonfinite)

    def forward(self, x: torch.Tensor, condition: torch.Tensor | None = None) -> torch.Tensor:
        return self.field(x, condition)

    def total_loss(self, batch: dict) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        terms = self.objective(self.field, batch)
        loss = sum(self.loss_weights.get(k, 1.0) * v for k, v in terms.items())
        return loss, terms

    def _last_checkpoint(self) -> str | None:
        cb = self.trainer.checkpoint_callback if self._trainer is not None else None
        return getattr(cb, "last_model_path", None) or None

    def on_train_batch_start(self, batch: dict, batch_idx: int) -> None:
        """Modules of the field whose behaviour follows the training step (the grid's coarse-to-fine levels)."""
        for m in self.field.modules():
            if hasattr(m, "set_training_step"):
                m.set_training_step(self.global_step)

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor | None:
        loss, terms = self.total_loss(batch)
        batch_size = batch["points"].shape[0] * batch["points"].shape[1]
        if not is_finite_scalar(loss):
            self.guard.bad("loss", self.global_step, self._last_checkpoint())
            self.log("train/skipped_steps", float(self.guard.skipped), batch_size=batch_size)
            return None  # Lightning skips backward and the optimiser step
        self.log("train/loss", loss, prog_bar=True, batch_size=batch_size)
        for k, v in terms.items():
            self.log(f"train/{k}", v, batch_size=batch_size)
        return loss

    def on_before_optimizer_step(self, optimizer) -> None:
        grads = [p.grad for p in self.parameters() if p.grad is not None]
        if not grads:  # the step was skipped in training_step (non-finite loss): nothing to check
            return
        if all_finite(grads):
            self.guard.good()
            return
        self.guard.bad("gradient", self.global_step, self._last_checkpoint())
        self.log("train/skipped_steps", float(self.guard.skipped))
        for p in self.parameters():  # Adam leaves parameters without a gradient untouched
            p.grad = None

    def parameter_groups(self) -> list[dict]:
        """The optimiser's parameter groups: one group, plus one per `_lr_scale` a parameter carries (e.g. the
        grid encoding's features, `model.encoding.lr_scale`), whose lr is the optimiser's lr times that scale."""
        plain, scaled = [], {}
        for p in self.parameters():
            scale = getattr(p, "_lr_scale", 1.0)
            (plain if scale == 1.0 else scaled.setdefault(scale, [])).append(p)
        base_lr = getattr(self._optimizer, "keywords", {}).get("lr")
        groups = [{"params": plain}] if plain else []
        for scale, params in scaled.items():
            if base_lr is None:
                raise ValueError("a parameter with an lr scale needs an optimizer with an explicit lr")
            groups.append({"params": params, "lr": base_lr * scale})
        return groups

    def configure_optimizers(self):
        opt = self._optimizer(params=self.parameter_groups())
        if self._scheduler is None:
            return opt
        return {"optimizer": opt, "lr_scheduler": {"scheduler": self._scheduler(optimizer=opt),
                                                    "interval": "step", "frequency": 1}}

    def on_save_checkpoint(self, checkpoint: dict) -> None:
        bad = nonfinite_entries(checkpoint["state_dict"])
        if bad:  # never write a poisoned checkpoint
            raise RuntimeError(f"refusing to save a checkpoint with non-finite parameters: {bad[:5]}")
        checkpoint["config"] = self.run_config
        if hasattr(self.objective, "state_dict"):  # e.g. the surface loss's choice of evaluation (exact resume)
            checkpoint["objective_state"] = self.objective.state_dict()

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        if "objective_state" in checkpoint and hasattr(self.objective, "load_state_dict"):
            self.objective.load_state_dict(checkpoint["objective_state"])
