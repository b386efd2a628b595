"""The settings of a training run: its own top-level keys (`RunSettings`, with `budget:` and `mesh:`) and the
rule of every value a user sets inside the instantiated groups (data, model, objective, ...), each written once.

`RunSettings`' defaults are what conf/train.yaml composes first (through the ConfigStore, `config.store`); a
top-level key it does not have (`+stepz=3`) is refused. The groups' keys are the constructor arguments of their
`_target_`s (an argument the target does not take is refused when the run is built, `training.check_arguments`);
`GROUP_RULES` says what each value may be, by the key's place in the config.
"""

from __future__ import annotations

from dataclasses import dataclass

from deepcurrents.choices import ACTIVATIONS, FRAMES, GRAD_MODES, MATMUL_PRECISIONS, PRECISIONS
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.rules import (
    COUNT,
    COUNT0,
    FINITE,
    FRACTION,
    INTERVAL,
    NON_NEGATIVE,
    POSITIVE,
    SWITCH,
    TEXT,
    Choice,
    Count,
    Maybe,
    Number,
    Rule,
)
from deepcurrents.config.settings import defaults, setting

# numpy's and Lightning's seeds are 32-bit.
MAX_SEED = 2**32 - 1
# The instantiated groups of a run (conf/<group>/), and Hydra's own: keys of the composed config beside
# `RunSettings`' fields.
GROUPS = ("paths", "model", "boundary", "data", "eval", "objective", "optimizer", "scheduler", "trainer", "logger",
          "callbacks", "hydra")


class Anything(Rule):
    """A value checked by its own code (a path that must exist, a mapping of weights, a count of cores)."""

    allowed = "a value"

    def ok(self, v) -> bool:
        return True


@dataclass
class BudgetSettings:
    """A run that trains for a time (`callbacks.TrainingClock`; checked by `validation.budget_seconds`)."""

    train_seconds: float | None = setting(None, Anything(), "stop after this many seconds of training, "
                                                           "evaluations excluded (null: trainer.max_steps)")
    eval_at_seconds: list = setting(None, Anything(), "mesh and score the surface at these training times "
                                                      "(quality_curve.json)")

    def __post_init__(self):
        self.eval_at_seconds = [] if self.eval_at_seconds is None else self.eval_at_seconds


@dataclass
class RunSettings:
    """The run's own keys (each: its default, its rule, what it does)."""

    task_name: str = setting("train", TEXT, "names the output folder outputs/<task_name>/<time>")
    seed: int = setting(0, Count(0, MAX_SEED), "seeds torch, numpy, python and the sample stream")
    ckpt_path: str | None = setting(None, Maybe(TEXT), "resume from this Lightning checkpoint")
    resume: bool = setting(False, SWITCH, "resume from <output_dir>/checkpoints/last.ckpt if it exists")
    resume_anyway: bool = setting(False, SWITCH, "resume a checkpoint whose boundary, target or network differ "
                                                 "(logged)")
    init_from: str | None = setting(None, Anything(), "a warm start: this checkpoint's network weights, then a "
                                                      "fresh optimizer, schedule and step 0")
    optimized_metric: str | None = setting(None, Maybe(TEXT), "a key of metrics.json returned to a sweeper")
    matmul_precision: str = setting("highest", Choice(MATMUL_PRECISIONS), "torch.set_float32_matmul_precision")
    loss_weights: dict = setting(None, Anything(), "weight per loss term name (default 1)")
    num_threads: int | None = setting(None, Anything(), "torch intra-op threads (null: torch's default, all cores)")
    vars: dict = setting(None, Anything(), "free values for an experiment's or a sweep's own interpolations "
                                           "(read by no code)")
    budget: BudgetSettings = setting(None, Anything(), "time-to-quality: train for a time, evaluate at times")
    mesh: MeshSettings = setting(None, Anything(), "how the surface is meshed and measured")

    def __post_init__(self):  # mutable defaults, each a fresh copy
        self.loss_weights = {} if self.loss_weights is None else self.loss_weights
        self.vars = {} if self.vars is None else self.vars
        self.budget = BudgetSettings() if self.budget is None else self.budget
        self.mesh = MeshSettings() if self.mesh is None else self.mesh


def run_defaults() -> dict:
    """What conf/train.yaml composes first: `RunSettings()` as plain containers."""
    return defaults(RunSettings)


# Local codes are coarse, part-sized cells (4³–8³); beyond 32³ cells × 16 features a shape's lattice holds 575k
# numbers that every held-out fit optimises, and a fine lattice is the feature grid's job (model=grid).
MAX_LOCAL_CELLS = 32
# Adam moves each weight by about lr per step: beyond this every step is noise, and near 3e37 its first step
# overflows fp32.
MAX_LEARNING_RATE = 1e3
# What each value inside the instantiated groups may be, by its dotted key (a key a config does not have is
# skipped: another application's, a model without that part).
GROUP_RULES: dict[str, Rule] = {
    # data: the datamodules' own settings are checked by their class (config.data); the prepared loop count
    "data.num_loops": COUNT,
    # model: f_θ and the shape space's auto-decoder (conf/model/*.yaml)
    "model.width": COUNT, "model.hidden_layers": COUNT, "model.latent_dim": COUNT,
    "model.boundary_channels": COUNT, "model.num_shapes": COUNT, "model.num_loops": COUNT,
    "model.code_std": POSITIVE, "model.code_lr_scale": POSITIVE, "model.compile": SWITCH,
    "model.activation": Choice(ACTIVATIONS), "model.frame": Choice(FRAMES), "model.precision": Choice(PRECISIONS),
    "model.grad": Choice(GRAD_MODES),
    # model.local_*: the shape space's local codes (models.local_codes; 0 cells: none, the paper)
    "model.local_resolution": Count(0, MAX_LOCAL_CELLS, why="cells per axis; 0: no local codes"),
    "model.local_features": COUNT, "model.local_std": NON_NEGATIVE,
    "model.local_dropout": Number(low=0, below=1, why="the share of local-code vertices dropped in training"),
    "model.local_bounds": INTERVAL,
    # model.deformation_*: the template shape space's deformation network (models.template_field)
    "model.deformation_frequencies": COUNT, "model.deformation_sigma": POSITIVE, "model.deformation_width": COUNT,
    "model.deformation_layers": COUNT,
    # model.encoding: the RFF and the grid (conf/model/encoding/*.yaml)
    "model.encoding.num_frequencies": COUNT, "model.encoding.levels": COUNT,
    "model.encoding.features_per_level": COUNT, "model.encoding.base_resolution": COUNT,
    "model.encoding.max_resolution": COUNT, "model.encoding.log2_table_size": COUNT,
    "model.encoding.sigma": POSITIVE, "model.encoding.lr_scale": POSITIVE, "model.encoding.include_input": SWITCH,
    # boundary: the named curves (conf/boundary/*.yaml)
    "boundary.n": Count(3, why="vertices per loop"), "boundary.radius": POSITIVE, "boundary.half_height": POSITIVE,
    "boundary.z": FINITE,
    # optimizer, scheduler (the objectives' own settings: config.objective)
    "optimizer.lr": Number(low=0, above=True, high=MAX_LEARNING_RATE), "optimizer.weight_decay": NON_NEGATIVE,
    "scheduler.step_size": COUNT, "scheduler.warmup_steps": COUNT0, "scheduler.final_fraction": FRACTION,
    "scheduler.gamma": FRACTION,
    # callbacks
    "callbacks.surface.every_n_steps": COUNT0, "callbacks.checkpoint.every_n_train_steps": COUNT0,
    "callbacks.progress_bar.refresh_rate": COUNT0,
}
# The identity encoding (the no-RFF ablation) takes null for the RFF's settings.
IDENTITY_ENCODING = "deepcurrents.models.fourier.IdentityEncoding"
RFF_ONLY_KEYS = ("model.encoding.num_frequencies", "model.encoding.sigma")
