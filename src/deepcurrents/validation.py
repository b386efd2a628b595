"""One validation layer for the values a user sets: checked on the composed config before any work is done.

Every rule names a dotted key and what it allows; a key the composed config does not have (another
application's, a model without that part) is skipped, so one table serves every experiment. A value that
breaks a rule raises `ConfigError` with one line: the key, the value, what is allowed. Checks that need more
than the value (a boundary inside the domain, a checkpoint of this run's kind) live beside what they check and
run when it is built, still before the first step.
"""

from __future__ import annotations

import math

from omegaconf import DictConfig, ListConfig, OmegaConf

from deepcurrents.errors import ConfigError

# Counts: number of samples, steps, units, layers, codes, cells, threads. At least one.
POSITIVE_INTS = (
    "data.points_per_step", "data.surface_points_per_step", "data.points_per_shape", "data.surface_points_per_shape",
    "data.shapes_per_batch", "data.num_shapes", "data.num_loops", "data.eval_samples", "data.fit_steps",
    "model.width", "model.hidden_layers", "model.latent_dim", "model.boundary_channels", "model.num_shapes",
    "model.num_loops", "model.encoding.num_frequencies", "model.encoding.levels", "model.encoding.features_per_level",
    "model.encoding.base_resolution", "model.encoding.max_resolution", "model.encoding.log2_table_size",
    "mesh.resolution", "scheduler.step_size", "callbacks.checkpoint.every_n_train_steps", "num_threads",
    "callbacks.progress_bar.refresh_rate",
)
# Counts where 0 means "none" / "off".
NON_NEGATIVE_INTS = ("mesh.mass_samples", "callbacks.surface.every_n_steps", "data.num_workers",
                     "scheduler.warmup_steps", "seed", "data.index")
# Rates and scales that must be > 0 (and finite).
POSITIVE_FLOATS = ("optimizer.lr", "model.encoding.sigma", "data.boundary_sigma", "data.near_surface_radius",
                   "data.fit_lr", "data.fscore_tau", "model.code_std", "model.encoding.lr_scale")
NON_NEGATIVE_FLOATS = ("mesh.prune_delta", "data.shift", "data.rotation_deg", "optimizer.weight_decay")
# Shares of something, in [0, 1].
FRACTIONS = ("data.boundary_weighted_fraction", "scheduler.final_fraction", "scheduler.gamma")
# Shares in [0, 1): all of the samples near Σ would leave the rest of U unsampled (the weights need both parts).
HALF_OPEN_FRACTIONS = ("data.near_surface_fraction",)
# Boxes [lo, hi] with lo < hi.
INTERVALS = ("data.domain", "data.mesh_bounds")
# Ranges of a draw, [lo, hi] with 0 < lo <= hi (lo = hi: a constant).
POSITIVE_RANGES = ("data.surface_eps", "data.loop_scale")
# Keys that are a count or null.
NULLABLE = {"num_threads", "model.encoding.num_frequencies", "model.encoding.sigma"}


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _select(cfg: DictConfig, key: str):
    """(present, value) of a dotted key; interpolations resolved. A missing key or a `???` is absent."""
    try:
        v = OmegaConf.select(cfg, key, throw_on_missing=False, default=_ABSENT)
    except Exception as e:  # noqa: BLE001 - an interpolation that cannot resolve is the user's error too
        raise ConfigError(f"{key}: {e}") from None
    return v is not _ABSENT, v


_ABSENT = object()


def _rule(key: str, v, ok: bool, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={v!r}: must be {allowed}")


def validate_config(cfg: DictConfig) -> None:
    """Refuse the first value that breaks a rule, naming the key (see the module docstring)."""
    for key in POSITIVE_INTS + NON_NEGATIVE_INTS + POSITIVE_FLOATS + NON_NEGATIVE_FLOATS + FRACTIONS \
            + HALF_OPEN_FRACTIONS + INTERVALS + POSITIVE_RANGES:
        present, v = _select(cfg, key)
        if not present or (v is None and key in NULLABLE):
            continue
        if key in POSITIVE_INTS:
            _rule(key, v, _is_int(v) and v > 0, "a positive integer" + (" or null" if key in NULLABLE else ""))
        elif key in NON_NEGATIVE_INTS:
            _rule(key, v, _is_int(v) and v >= 0, "a non-negative integer")
        elif key in POSITIVE_FLOATS:
            _rule(key, v, _is_number(v) and v > 0, "a positive finite number")
        elif key in NON_NEGATIVE_FLOATS:
            _rule(key, v, _is_number(v) and v >= 0, "a non-negative finite number")
        elif key in FRACTIONS:
            _rule(key, v, _is_number(v) and 0 <= v <= 1, "a number in [0, 1]")
        elif key in HALF_OPEN_FRACTIONS:
            _rule(key, v, _is_number(v) and 0 <= v < 1, "a number in [0, 1) (0: uniform sampling)")
        else:
            pair = list(v) if isinstance(v, (list, tuple, ListConfig)) else None
            ok = pair is not None and len(pair) == 2 and all(_is_number(x) for x in pair)
            if key in INTERVALS:
                _rule(key, v, ok and pair[0] < pair[1], "[lo, hi] with lo < hi")
            else:
                _rule(key, v, ok and 0 < pair[0] <= pair[1], "[lo, hi] with 0 < lo <= hi")
