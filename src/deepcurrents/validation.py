"""One validation layer for the values a user sets: checked on the composed config before any work is done.

The rules live with what they describe (`deepcurrents.config`: `RunSettings` for the run's own keys,
`MeshSettings` for `mesh:`, the application's `eval:` class, `GROUP_RULES` for the values inside the instantiated groups); a key the composed
config does not have (another application's, a model without that part) is skipped, so one table serves every
experiment. A value that breaks a rule raises `ConfigError` with one line: the key, the value, what is allowed. Checks that need more
than the value (a boundary inside the domain, a checkpoint of this run's kind) live beside what they check and
run when it is built, still before the first step.
"""

from __future__ import annotations

import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from deepcurrents import applications
from deepcurrents.config.data import SETTINGS_OF_TARGET as DATA_OF_TARGET
from deepcurrents.config.mesh import PREFIX as MESH_PREFIX
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.objective import SETTINGS_OF_TARGET as OBJECTIVE_OF_TARGET
from deepcurrents.config.rules import NON_NEGATIVE
from deepcurrents.config.rules import is_int as _is_int
from deepcurrents.config.run import (
    GROUP_RULES,
    GROUPS,
    IDENTITY_ENCODING,
    RFF_ONLY_KEYS,
    Anything,
    RunSettings,
)
from deepcurrents.config.settings import check_fields, rules_of, unknown_key
from deepcurrents.errors import ConfigError
from deepcurrents.utils.memory import estimate_grid_bytes, require_memory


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


def check_required(cfg: DictConfig) -> None:
    """A `???` the user must fill (`boundary=file` without `boundary.path`), named with how to give it."""
    def walk(node, path: str):
        for key in node:
            dotted = f"{path}{key}"
            if OmegaConf.is_missing(node, key):
                raise ConfigError(f"{dotted}: required, and not given; add {dotted}=<value> to the command")
            if not OmegaConf.is_interpolation(node, key) and isinstance(node[key], DictConfig):
                walk(node[key], dotted + ".")

    walk(cfg, "")


def validate_config(cfg: DictConfig) -> None:
    """Refuse the first key no setting has and the first value that breaks its rule, naming the key (see the
    module docstring)."""
    check_required(cfg)
    own = rules_of(RunSettings)
    for key in cfg:
        if key not in own and key not in GROUPS:
            raise unknown_key("", key, [*own, *GROUPS])
    for key, rule in own.items():  # the values a rule of its own describes (the others are checked below)
        present, v = _select(cfg, key)
        if present and not isinstance(rule, Anything):
            rule.check(key, v)
    present, mesh = _select(cfg, "mesh")
    if present and mesh is not None:
        check_fields(MeshSettings, MESH_PREFIX, mesh)
    for group, classes in (("data", DATA_OF_TARGET), ("objective", OBJECTIVE_OF_TARGET)):
        settings = classes.get(str(_select(cfg, f"{group}._target_")[1]))
        for key, rule in (rules_of(settings).items() if settings else ()):  # config.data, config.objective
            present, v = _select(cfg, f"{group}.{key}")
            if present:
                rule.check(f"{group}.{key}", v)
    present, evaluation = _select(cfg, "eval")
    app = applications.of_target(_select(cfg, "data._target_")[1])
    if present and app is not None:
        app.eval_settings(evaluation)  # its class's keys and rules (config.evaluation)
    identity = _select(cfg, "model.encoding._target_")[1] == IDENTITY_ENCODING
    for key, rule in GROUP_RULES.items():
        present, v = _select(cfg, key)
        if present and not (v is None and identity and key in RFF_ONLY_KEYS):
            rule.check(key, v)
    present, weights = _select(cfg, "loss_weights")
    for name, w in (weights.items() if present and weights is not None else ()):
        NON_NEGATIVE.check(f"loss_weights.{name}", w)
    present, level = _select(cfg, "mesh.level")
    if present:
        app = applications.of_target(_select(cfg, "data._target_")[1])
        _rule("mesh.level", level, level == "boundary" or app is None or app.has_target_surface,
              "boundary for a minimal surface (surface averages f over a target mesh, and this run has none)")
    present, rho = _select(cfg, "mesh.prune_relative")
    if present:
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
