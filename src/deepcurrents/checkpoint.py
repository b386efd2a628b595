"""Load what a run saved: its config and its field, from a checkpoint alone (safe: weights_only=True)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

from deepcurrents.config.evaluation import MOVED_KEYS
from deepcurrents.errors import DeepCurrentsError


class CheckpointError(DeepCurrentsError):
    """A checkpoint that cannot be used (missing, unreadable, or without the run config)."""


# torch.save writes a zip archive (since torch 1.6): a file that does not start like one is no checkpoint.
TORCH_ZIP_MAGIC = b"PK\x03\x04"
# The checkpoint tools rebuild the saved config's `model` and `data` (their `_target_`s are imported and called):
# there only the project's own classes are allowed, so that a checkpoint from elsewhere cannot name `os.system`
# or the like (weights_only protects the tensors, not the config).
INSTANTIATED_SECTIONS = ("model", "data")
ALLOWED_TARGET_PREFIXES = ("deepcurrents.",)
# Keys of the run config that decide what a checkpoint's weights mean: a resume that changes one of them
# would continue another problem (another boundary, target or network) without a word.
RESUME_IDENTITY_KEYS = ("boundary", "data._target_", "data.category", "data.index", "data.mesh_path", "data.num_shapes",
                        "data.num_loops", "data.start", "data.end", "model")
# Model keys (at any depth) that change how the same weights are computed, initialised or stepped, not what they
# are: the arithmetic, the RFF projection's seed and σ (B is a saved buffer), the features' lr and the codes' init.
RESUME_FREE_MODEL_KEYS = ("precision", "compile", "grad", "seed", "sigma", "lr_scale", "code_std")


def _short(e: BaseException) -> str:
    """An exception as one short line (torch's load errors run over several paragraphs)."""
    line = next((ln.strip() for ln in str(e).splitlines() if ln.strip()), "")
    return f"{type(e).__name__}: {line[:160]}" if line else type(e).__name__


def check_checkpoint_file(path: str | Path) -> Path:
    """The path of an existing file that starts like a torch checkpoint, else `CheckpointError` naming the problem:
    the cheap part of `load_checkpoint`, which the scripts run before importing torch."""
    path = Path(path)
    if not str(path) or not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist" if not path.is_dir()
                              else f"checkpoint {path} is a folder; give its checkpoints/last.ckpt")
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if magic != TORCH_ZIP_MAGIC:
        raise CheckpointError(f"{path}: not a loadable checkpoint (not a torch zip archive: another format, or "
                              "corrupt)")
    return path


def load_checkpoint(path: str | Path) -> dict:
    """torch.load with weights_only=True (a checkpoint from elsewhere cannot run code when loaded), checked to be
    a deepcurrents checkpoint whose config names only the project's classes (after `upgraded_config`).
    `CheckpointError` otherwise."""
    import torch

    path = check_checkpoint_file(path)
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - every unreadable file becomes one clear error
        why = ("it holds objects other than tensors and plain values, which are never unpickled"
               if "Weights only load failed" in str(e) else f"truncated or corrupt: {_short(e)}")
        raise CheckpointError(f"{path}: not a loadable checkpoint ({why})") from None
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or not isinstance(ckpt.get("config"), dict) \
            or not ckpt["config"]:
        raise CheckpointError(f"{path}: not a deepcurrents checkpoint (no state_dict or no saved config)")
    ckpt["config"] = upgraded_config(ckpt["config"])  # classes that have moved, read where they are now
    for section in INSTANTIATED_SECTIONS:
        for target in _targets(ckpt["config"].get(section)):
            if not _is_project_object(target):
                raise CheckpointError(f"{path}: its config names {target!r}, not a class of this project; refused "
                                      "(rebuilding the network would import and call it)")
    return ckpt


def _is_project_object(target) -> bool:
    """Whether a `_target_` resolves to a class or function defined in the project (not merely reached through
    one of its modules: `deepcurrents.x.os.system` is os.system). Only `deepcurrents.` paths are imported."""
    import importlib

    if not isinstance(target, str) or not target.startswith(ALLOWED_TARGET_PREFIXES):
        return False
    parts = target.split(".")
    for i in range(len(parts) - 1, 0, -1):  # the longest importable module prefix, then attributes
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for name in parts[i:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return callable(obj) and str(getattr(obj, "__module__", "")).startswith(ALLOWED_TARGET_PREFIXES)
    return False


def _targets(node):
    """Every `_target_` value in a nested config."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "_target_":
                yield v
            else:
                yield from _targets(v)
    elif isinstance(node, list):
        for v in node:
            yield from _targets(v)


# Classes that moved after checkpoints naming them were written (the planar application): a saved
# config's old `_target_` is read as the new one.
MOVED_TARGETS = {"deepcurrents.planar.PlanarPairData": "deepcurrents.data.planar.PlanarPairData",
                 "deepcurrents.planar.PlanarCurrentObjective": "deepcurrents.objectives.PlanarCurrentObjective",
                 "deepcurrents.planar.SemicircleMetric": "deepcurrents.riemannian_metric.SemicircleMetric"}


def upgraded_config(node):
    """A saved run config (plain containers) as this version reads it: every moved `_target_` renamed
    (`MOVED_TARGETS`), and the evaluation settings an older run kept under `data:` moved to `eval:`
    (`config.evaluation.MOVED_KEYS`; a null there was "the default" and is dropped)."""
    node = _renamed_targets(node)
    if isinstance(node, dict) and isinstance(node.get("data"), dict):
        data, evaluation = dict(node["data"]), dict(node.get("eval") or {})
        for old, new in MOVED_KEYS.items():
            key = old.split(".", 1)[1]
            if key in data:
                value = data.pop(key)
                if value is not None:
                    evaluation.setdefault(new.split(".", 1)[1], value)
        node = {**node, "data": data}
        if evaluation:
            node["eval"] = evaluation
    return node


def _renamed_targets(node):
    if isinstance(node, dict):
        return {k: MOVED_TARGETS.get(v, v) if k == "_target_" and isinstance(v, str) else _renamed_targets(v)
                for k, v in node.items()}
    if isinstance(node, list):
        return [_renamed_targets(v) for v in node]
    return node


def load_field(path: str | Path, device: str = "cpu"):
    """(field, config) from a checkpoint: the network is rebuilt from the saved config, then loaded."""
    import hydra

    ckpt = load_checkpoint(path)
    cfg = OmegaConf.create(ckpt["config"])
    try:
        field = hydra.utils.instantiate(cfg.model)
    except Exception as e:  # noqa: BLE001 - a config this version cannot build
        raise CheckpointError(f"{path}: its network cannot be rebuilt by this version ({_short(e)})") from None
    state = {k[len("field."):]: v for k, v in ckpt["state_dict"].items() if k.startswith("field.")}
    try:
        field.load_state_dict(state)
    except RuntimeError as e:
        raise CheckpointError(f"{path}: its weights do not fit the network its config describes ({_short(e)})") \
            from None
    return field.to(device).eval(), cfg


def _selected(container: dict, key: str):
    node = container
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return _without_free_keys(node) if key == "model" else node


def _without_free_keys(node):
    if isinstance(node, dict):
        return {k: _without_free_keys(v) for k, v in node.items() if k not in RESUME_FREE_MODEL_KEYS}
    return node


def check_resume(path: str | Path, run_config: dict, anyway: bool = False) -> dict:
    """The checkpoint a run resumes from, refused (`CheckpointError`) when it is unreadable or of another problem:
    its boundary, target, data kind or network (`RESUME_IDENTITY_KEYS`) differ from the run's. With `anyway`
    the differences are only logged."""
    import logging

    ckpt = load_checkpoint(path)
    saved = ckpt["config"]
    for key in RESUME_IDENTITY_KEYS:
        mine, theirs = _selected(run_config, key), _selected(saved, key)
        if mine == theirs:
            continue
        key, theirs, mine = _first_difference(key, theirs, mine)
        what = f"{path} was trained with {key}={_brief(theirs)}, this run has {key}={_brief(mine)}"
        if not anyway:
            raise CheckpointError(f"{what}; resuming would continue another problem (resume_anyway=true to "
                                  "force it, or start without ckpt_path)")
        logging.getLogger(__name__).warning("resume_anyway: %s", what)
    return ckpt


def _first_difference(key: str, a, b):
    """(dotted key, a's value, b's value) of the first leaf where two nested configs differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if a.get(k) != b.get(k):
                return _first_difference(f"{key}.{k}", a.get(k), b.get(k))
    return key, a, b


def _brief(v) -> str:
    text = str(v)
    return text if len(text) <= 80 else text[:77] + "..."


def load_shape_space(path: str | Path, category: str | None = None):
    """(ShapeSpaceField, config) of a shape-space checkpoint; a clear error for a checkpoint of another
    application, or when `category` (the category the caller's shapes come from) is not the checkpoint's:
    one shape space covers one category, so shapes of two categories cannot be interpolated or fitted in it."""
    from deepcurrents.errors import ConfigError
    from deepcurrents.models.shape_space import ShapeSpaceField

    field, cfg = load_field(path)
    if not isinstance(field, ShapeSpaceField):
        raise ConfigError(f"{path}: not a shape-space checkpoint (its model is {cfg.model.get('_target_')}); "
                          "train one with python src/train.py exp=hands_cpu")
    if category is not None and category != cfg.data.category:
        raise ConfigError(f"category={category}: {path} is a shape space of {cfg.data.category}; shapes of another "
                          f"category cannot be interpolated or fitted in it (train a shape space on {category}, "
                          f"e.g. python src/train.py exp={category}_cpu)")
    return field, cfg
