"""One validation layer for the values a user sets: checked on the composed config before any work is done.

Every rule names a dotted key and what it allows; a key the composed config does not have (another
application's, a model without that part) is skipped, so one table serves every experiment. A value that
breaks a rule raises `ConfigError` with one line: the key, the value, what is allowed. Checks that need more
than the value (a boundary inside the domain, a checkpoint of this run's kind) live beside what they check and
run when it is built, still before the first step.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from omegaconf import DictConfig, ListConfig, OmegaConf

from deepcurrents import applications
from deepcurrents.choices import ACTIVATIONS, FIT_INITS, FRAMES
from deepcurrents.errors import ConfigError
from deepcurrents.utils.memory import estimate_grid_bytes, require_memory

# A marching-cubes grid coarser than this resolves no surface of the method's scenes (U's width / 8 = 0.25).
MIN_MESH_RESOLUTION = 8
# Sobol samples of the mass estimate: 2**18 (the default) already puts its quadrature error far below the
# quality margins; 64 times that is the most that can still matter, and bounds the estimate's time.
MAX_MASS_SAMPLES = 2**24
# numpy's and Lightning's seeds are 32-bit.
MAX_SEED = 2**32 - 1

# Counts: number of samples, steps, units, layers, codes, cells. At least one.
POSITIVE_INTS = (
    "data.points_per_step", "data.surface_points_per_step", "data.points_per_shape", "data.surface_points_per_shape",
    "data.shapes_per_batch", "data.num_shapes", "data.num_loops", "data.eval_samples", "data.fit_steps",
    "model.width", "model.hidden_layers", "model.latent_dim", "model.boundary_channels", "model.num_shapes",
    "model.num_loops", "model.encoding.num_frequencies", "model.encoding.levels", "model.encoding.features_per_level",
    "model.encoding.base_resolution", "model.encoding.max_resolution", "model.encoding.log2_table_size",
    "scheduler.step_size",
)
# Counts where 0 means "none" / "off" (Lightning: a refresh rate or checkpoint interval of 0 disables it).
NON_NEGATIVE_INTS = ("callbacks.surface.every_n_steps", "data.num_workers", "scheduler.warmup_steps", "data.index",
                     "callbacks.checkpoint.every_n_train_steps", "callbacks.progress_bar.refresh_rate",
                     "data.interpolant_points", "data.sharpness_samples", "data.interpolant_start_step")
# Counts with bounds of their own: key -> (lowest, highest, why).
BOUNDED_INTS = {
    "mesh.resolution": (MIN_MESH_RESOLUTION, None, ""),
    "mesh.mass_samples": (0, MAX_MASS_SAMPLES, "0 skips the mass estimate"),
    "seed": (0, MAX_SEED, ""),
    "boundary.n": (3, None, "vertices per loop"),
}
# Rates and scales that must be > 0 (and finite).
POSITIVE_FLOATS = ("optimizer.lr", "model.encoding.sigma", "data.boundary_sigma", "data.near_surface_radius",
                   "data.near_boundary_radius",
                   "data.fit_lr", "data.fscore_tau", "model.code_std", "model.encoding.lr_scale", "boundary.radius",
                   "boundary.half_height", "model.code_lr_scale", "data.sharpness_radius")
NON_NEGATIVE_FLOATS = ("mesh.prune_delta", "data.shift", "data.rotation_deg", "optimizer.weight_decay")
FINITE_FLOATS = ("boundary.z",)
# Shares of something, in [0, 1].
FRACTIONS = ("data.boundary_weighted_fraction", "scheduler.final_fraction", "scheduler.gamma")
# Shares in [0, 1): all of the samples near Σ would leave the rest of U unsampled (the weights need both parts).
HALF_OPEN_FRACTIONS = ("data.near_surface_fraction", "data.near_boundary_fraction", "data.surface_bend_fraction")
# Switches: true or false only (a string such as "yes" would otherwise pass as true).
BOOLEANS = ("objective.surface_loss", "objective.code_penalty", "data.augment", "data.fit_to_box", "model.compile",
            "model.encoding.include_input")
# Boxes [lo, hi] with lo < hi.
INTERVALS = ("data.domain", "data.mesh_bounds")
# Ranges of a draw, [lo, hi] with 0 < lo <= hi (lo = hi: a constant).
POSITIVE_RANGES = ("data.surface_eps", "data.loop_scale")
# Where f is averaged for the level s of the extracted level set (`mesh.level`): "boundary" = over Γ (the paper,
# §5.2); "surface" = over area samples of the target mesh, where there is one (reconstructions, shape-space shapes):
# the level set then passes through the data on average instead of through the curve (a departure, docs/results.md).
LEVEL_RULES = ("boundary", "surface")
# The identity encoding (the no-RFF ablation) takes null for the RFF's settings.
IDENTITY_ENCODING = "deepcurrents.models.fourier.IdentityEncoding"
RFF_ONLY_KEYS = ("model.encoding.num_frequencies", "model.encoding.sigma")


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _select(cfg: DictConfig, key: str):
    """(present, value) of a dotted key; interpolations resolved. A missing key or a `???` is absent."""
    try:
        v = OmegaConf.select(cfg, key, throw_on_missing=False, default=_ABSENT)
    except Exception as e:  # noqa: BLE001 - an interpolation that cannot resolve is the user's error too
        first = next((ln for ln in str(e).splitlines() if ln.strip()), type(e).__name__)
        raise ConfigError(f"{key}: {first}") from None
    return v is not _ABSENT, v


_ABSENT = object()


def _rule(key: str, v, ok: bool, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={v!r}: must be {allowed}")


def _bounded(key: str, v, low: int, high: int | None, why: str) -> None:
    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"
    _rule(key, v, _is_int(v) and v >= low and (high is None or v <= high), allowed + (f" ({why})" if why else ""))


def validate_config(cfg: DictConfig) -> None:
    """Refuse the first value that breaks a rule, naming the key (see the module docstring)."""
    identity = _select(cfg, "model.encoding._target_")[1] == IDENTITY_ENCODING
    for key in POSITIVE_INTS + NON_NEGATIVE_INTS + tuple(BOUNDED_INTS) + POSITIVE_FLOATS + NON_NEGATIVE_FLOATS \
            + FINITE_FLOATS + FRACTIONS + HALF_OPEN_FRACTIONS + INTERVALS + POSITIVE_RANGES:
        present, v = _select(cfg, key)
        if not present or (v is None and identity and key in RFF_ONLY_KEYS):
            continue
        if key in POSITIVE_INTS:
            _rule(key, v, _is_int(v) and v > 0, "a positive integer")
        elif key in NON_NEGATIVE_INTS:
            _rule(key, v, _is_int(v) and v >= 0, "a non-negative integer")
        elif key in BOUNDED_INTS:
            _bounded(key, v, *BOUNDED_INTS[key])
        elif key in POSITIVE_FLOATS:
            _rule(key, v, _is_number(v) and v > 0, "a positive finite number")
        elif key in NON_NEGATIVE_FLOATS:
            _rule(key, v, _is_number(v) and v >= 0, "a non-negative finite number")
        elif key in FINITE_FLOATS:
            _rule(key, v, _is_number(v), "a finite number")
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
    for key in BOOLEANS:
        present, v = _select(cfg, key)
        if present:
            _rule(key, v, isinstance(v, bool), "true or false")
    present, weights = _select(cfg, "loss_weights")
    for name, w in (weights.items() if present and weights is not None else ()):
        _rule(f"loss_weights.{name}", w, _is_number(w) and w >= 0, "a non-negative finite number")
    present, activation = _select(cfg, "model.activation")
    if present:
        _rule("model.activation", activation, activation in ACTIVATIONS, f"one of {', '.join(ACTIVATIONS)}")
    present, frame = _select(cfg, "model.frame")
    if present:
        _rule("model.frame", frame, frame in FRAMES, f"one of {', '.join(FRAMES)}")
    present, init = _select(cfg, "data.fit_init")
    if present:
        _rule("data.fit_init", init, init in FIT_INITS, f"one of {', '.join(FIT_INITS)}")
    present, level = _select(cfg, "mesh.level")
    if present:
        _rule("mesh.level", level, level in LEVEL_RULES, f"one of {', '.join(LEVEL_RULES)}")
        app = applications.of_target(_select(cfg, "data._target_")[1])
        _rule("mesh.level", level, level == "boundary" or app is None or app.has_target_surface,
              "boundary for a minimal surface (surface averages f over a target mesh, and this run has none)")
    present, rho = _select(cfg, "mesh.prune_relative")
    if present:
        _rule("mesh.prune_relative", rho, _is_number(rho) and 0 <= rho < 1,
              "a number in [0, 1) (0: the paper's absolute δ alone)")
        app = applications.of_target(_select(cfg, "data._target_")[1])
        _rule("mesh.prune_relative", rho, rho == 0 or (app is not None and app.reads_prune_relative),
              "0 here: the relative threshold is read by the reconstruction evaluator only")
    present, threads = _select(cfg, "num_threads")
    if present and threads is not None:
        cores = os.cpu_count() or 1
        _rule("num_threads", threads, _is_int(threads) and 0 < threads <= cores,
              f"a positive integer up to this machine's {cores} cores, or null (torch's default)")
    require_parameter_memory(cfg)


# fp32 copies of each parameter while training: the value, its gradient and Adam's two moments.
TRAINING_COPIES_PER_PARAMETER = 4


def parameter_count(cfg: DictConfig) -> int:
    """Parameters the config's network will have, from its sizes alone (before anything is allocated): the
    decoder (input · width + (layers − 1) · width² + width), a grid encoding's tables, a shape space's codes."""
    m = cfg.get("model") or {}
    width, layers = m.get("width"), m.get("hidden_layers")
    if not (_is_int(width) and _is_int(layers)):
        return 0
    enc = m.get("encoding") or {}
    features = 3
    if _is_int(enc.get("num_frequencies")):
        features = 2 * enc["num_frequencies"]
    tables = 0
    if _is_int(enc.get("levels")) and _is_int(enc.get("features_per_level")):
        features = enc["levels"] * enc["features_per_level"] + 3
        if _is_int(enc.get("log2_table_size")):
            tables = enc["levels"] * enc["features_per_level"] * 2 ** min(enc["log2_table_size"], 62)
    for k in ("latent_dim", "boundary_channels"):
        if _is_int(m.get(k)):
            features += m[k]
    codes = m["num_shapes"] * m["latent_dim"] if _is_int(m.get("num_shapes")) and _is_int(m.get("latent_dim")) else 0
    return features * width + max(layers - 1, 0) * width * width + width + tables + codes


def require_parameter_memory(cfg: DictConfig) -> None:
    """Refuse a network whose parameters, gradients and optimiser state cannot fit (model.width=30000 ...)."""
    n = parameter_count(cfg)
    if n:
        require_memory(TRAINING_COPIES_PER_PARAMETER * 4 * n, f"a network of {n:.3g} parameters ({network_sizes(cfg)})",
                       "lower these sizes")


def network_sizes(cfg: DictConfig) -> str:
    """The config keys that size the network, as `key=value, ...` (for messages that refuse a size)."""
    m = cfg.get("model") or {}
    sizes = [f"model.{k}={m[k]}" for k in ("width", "hidden_layers", "latent_dim", "num_shapes") if k in m]
    enc = m.get("encoding") or {}
    sizes += [f"model.encoding.{k}={enc[k]}" for k in ("num_frequencies", "levels", "features_per_level",
                                                       "log2_table_size") if enc.get(k) is not None]
    return ", ".join(sizes)


def check_schedule_length(cfg: DictConfig) -> None:
    """trainer.max_steps: a positive step count, or -1 (endless) only with a training-time budget that ends it."""
    steps = cfg.trainer.get("max_steps")
    budget = (cfg.get("budget") or {}).get("train_seconds")
    if not isinstance(steps, int) or isinstance(steps, bool) or steps == 0 or steps < -1:
        raise ConfigError(f"trainer.max_steps={steps!r}: must be a positive number of steps "
                          "(or -1 with budget.train_seconds set)")
    if steps == -1 and budget is None:
        raise ConfigError("trainer.max_steps=-1 would train forever: give a step count, or end the run by time "
                          "with budget.train_seconds=<seconds>")


def budget_seconds(train_seconds, eval_at_seconds) -> tuple[float | None, list[float]]:
    """budget.train_seconds (> 0, or None) and budget.eval_at_seconds (increasing, > 0) as numbers, else
    `ConfigError` naming the key."""
    def seconds(v, key: str, allowed: str) -> float:
        t = _number_or_none(v)
        if t is None or not t > 0:
            raise ConfigError(f"{key}={v!r}: must be {allowed}")
        return t

    if train_seconds is not None:
        train_seconds = seconds(train_seconds, "budget.train_seconds", "a positive number of seconds or null")
    if isinstance(eval_at_seconds, (str, int, float)):
        raise ConfigError(f"budget.eval_at_seconds={eval_at_seconds!r}: must be a list of increasing positive seconds")
    times = [seconds(t, "budget.eval_at_seconds", "increasing positive seconds") for t in (eval_at_seconds or ())]
    if times != sorted(set(times)):
        raise ConfigError(f"budget.eval_at_seconds={list(eval_at_seconds)}: must be increasing positive seconds")
    return train_seconds, times


def _number_or_none(v) -> float | None:
    """v as a float (a number or numeric text; bools are not numbers), else None."""
    if isinstance(v, bool):
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def validate_run_config(cfg: DictConfig) -> None:
    """Every rule of `deepcurrents.validation`, the schedule's length and the time budget: one line naming the
    first bad key."""
    validate_config(cfg)
    check_schedule_length(cfg)
    budget = cfg.get("budget") or {}
    budget_seconds(budget.get("train_seconds"), budget.get("eval_at_seconds"))
    init = cfg.get("init_from")
    if init is not None and not (isinstance(init, str) and Path(init).is_file()):
        raise ConfigError(f"init_from={init!r}: no such checkpoint file (give the path of a last.ckpt to start from)")
    resolution = (cfg.get("mesh") or {}).get("resolution")
    if resolution:  # the final extraction's grid, refused now rather than after training
        require_memory(estimate_grid_bytes(int(resolution)), f"meshing at mesh.resolution={resolution}",
                       "lower mesh.resolution")
