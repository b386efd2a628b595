"""Shared behaviour of the entry scripts: the project's own errors are printed as one line, not a traceback."""

from __future__ import annotations

import sys
from pathlib import Path

from deepcurrents.config.evaluation import MOVED_KEYS
from deepcurrents.config.rules import TEXT, Rule
from deepcurrents.errors import ConfigError, DeepCurrentsError


def user_error_in(exc: BaseException) -> DeepCurrentsError | None:
    """The project's own error behind exc (Hydra wraps errors raised while instantiating), if any."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, DeepCurrentsError):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _hydra_job_dir() -> tuple[bool, Path | None]:
    """(is this job part of a multirun, its output folder), when running under Hydra."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        hc = HydraConfig.get()
        return hc.mode == RunMode.MULTIRUN, Path(hc.runtime.output_dir)
    except Exception:  # noqa: BLE001 - not under Hydra
        return False, None


def run_reporting_errors(fn, *args, **kwargs):
    """Call fn; a `DeepCurrentsError` prints 'error: <message>' to stderr and exits with status 2.

    Under Hydra, a run refused before it wrote anything of its own (`DeepCurrentsError.before_start`) leaves no
    run folder: the folder Hydra made for it is removed when it holds only Hydra's files. Any other failure is
    written to <job dir>/error.txt (what failed, in one line), so a failed run's folder never looks like a run in
    progress, and the results collector lists it as failed. In a multirun the error is re-raised instead of
    exiting, so that Hydra finishes the other jobs of the sweep (their results survive) and then reports the
    failure; each failed job keeps its folder and error.txt there, for the sweep's record.
    """
    try:
        return fn(*args, **kwargs)
    except Exception as e:
        multirun, job_dir = _hydra_job_dir()
        err = user_error_in(e)
        message = f"{type(err or e).__name__}: {err or e}"
        if job_dir is not None and job_dir.resolve() == Path.cwd().resolve():
            job_dir = None  # a job that runs in the working folder (data_prep) has no run folder of its own
        if job_dir is not None and not (err is not None and err.before_start and not multirun
                                        and discard_hydra_folder(job_dir)):
            from deepcurrents.utils.atomic import write_text_atomic

            line = (message.splitlines() or [message])[0]
            try:  # never let the report hide the error it reports
                write_text_atomic(job_dir / "error.txt", line.encode("utf-8", "backslashreplace").decode() + "\n")
            except OSError:
                pass
        if err is None or multirun:
            raise
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


# What Hydra writes into a job's folder before the task runs: its config copies and the job's log file.
HYDRA_OWN = (".hydra", "*.log")


def discard_hydra_folder(job_dir: Path, cwd: Path | None = None) -> bool:
    """Remove a job folder that holds only Hydra's own files (`HYDRA_OWN`), and its parents that are left empty
    below the working directory; True if it was removed. A folder with anything else in it is left as it is."""
    job_dir, cwd = Path(job_dir).resolve(), (cwd or Path.cwd()).resolve()
    if not job_dir.is_dir() or job_dir == cwd or job_dir in cwd.parents:
        return False
    entries = list(job_dir.iterdir())
    if any(not any(p.match(pattern) for pattern in HYDRA_OWN) or (p.is_dir() and p.name != ".hydra")
           for p in entries):
        return False
    import logging
    import shutil

    for handler in logging.getLogger().handlers:  # the job log Hydra opened there
        if isinstance(handler, logging.FileHandler) and Path(handler.baseFilename).parent == job_dir:
            handler.close()
    shutil.rmtree(job_dir, ignore_errors=True)
    for parent in job_dir.parents:
        if parent == cwd or cwd not in parent.parents or any(parent.iterdir()):
            break
        parent.rmdir()
    return not job_dir.exists()


def parse_key_values(argv: list[str], keys: dict[str, Rule] | tuple[str, ...], required: tuple[str, ...],
                     usage: str) -> dict:
    """`key=value` arguments of the key=value scripts → dict of values.

    keys: the allowed keys, each with its `Rule` (`deepcurrents.config.rules`; a settings class gives its fields'
    with `config.settings.argument_rules`); a tuple: all non-empty text. Unknown keys, missing required ones and
    values that are not of their kind raise `ConfigError` naming the key (with the usage line).
    """
    rules = keys if isinstance(keys, dict) else dict.fromkeys(keys, TEXT)
    args = {}
    for a in argv:
        key, sep, value = a.partition("=")
        if not sep or key not in rules:
            raise ConfigError(f"unknown argument {a!r}; use key=value with key in {', '.join(rules)}")
        parsed = rules[key].parse(value)
        if parsed is None:
            raise ConfigError(f"{key}={value!r}: must be {rules[key].allowed}")
        args[key] = parsed
    missing = [k for k in required if k not in args]
    if missing:
        raise ConfigError(f"missing {', '.join(missing)}; usage: {usage}")
    return args


HELP_FLAGS = ("-h", "--help")


def run_script(fn, argv: list[str], doc: str | None):
    """The entry point of a key=value script: `-h`/`--help` prints the script's docstring, else `fn(argv)`."""
    if any(a in HELP_FLAGS for a in argv):
        print((doc or "").strip())
        sys.exit(0)
    return run_reporting_errors(fn, argv)


def hydra_error_line(e: BaseException) -> str:
    """Hydra's composition errors (several lines, a search path, a list of options) as one line."""
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    if "Config search path:" in lines:
        lines = lines[:lines.index("Config search path:")]
    if not lines:
        return type(e).__name__
    head, rest = lines[0], [ln for ln in lines[1:] if not ln.startswith("See https://hydra.cc")]
    if rest and rest[0].startswith("Available options"):
        return f"{head}; {rest[0]} {', '.join(rest[1:])}"
    return " ".join([head, *rest])


# Config groups that train.yaml's defaults list holds as null (Lightning-Hydra-Template's shape). Hydra refuses
# `+exp=hands` for a group already in the defaults list; the commands written before it was there keep working.
SELECTED_GROUPS = ("exp", "ablation", "debug")


def canonical_overrides(argv: list[str]) -> list[str]:
    """argv with `+exp=`, `+ablation=`, `+debug=` written as `exp=`, `ablation=`, `debug=` (the same choice)."""
    prefixes = tuple(f"+{g}=" for g in SELECTED_GROUPS)
    return [a[1:] if a.startswith(prefixes) else a for a in argv]


def precheck_overrides(config_dir: Path, config_name: str, argv: list[str], validate=None) -> None:
    """Compose the config of a plain run (no Hydra flags) before Hydra starts it, so that an override Hydra
    cannot parse or apply, and a value `validate(cfg)` refuses, is one line and exit status 2, and no run folder
    is created for a run that cannot start. Runs with flags (-m, --cfg, --help, ...) go to Hydra unchanged."""
    if any(a.startswith(("-", "hydra.mode", "hydra/sweeper")) for a in argv):
        return
    for a in argv:
        key = a.lstrip("+~").split("=", 1)[0]
        if key in MOVED_KEYS:
            print(f"error: {key} is now {MOVED_KEYS[key]} (the evaluation's settings left data:); "
                  f"use {MOVED_KEYS[key]}={a.split('=', 1)[1] if '=' in a else '...'}", file=sys.stderr)
            sys.exit(2)
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        with initialize_config_dir(config_dir=str(Path(config_dir).resolve()), version_base="1.3"):
            cfg = compose(config_name, overrides=list(argv))
    except (HydraException, OmegaConfBaseException) as e:
        print(f"error: {hydra_error_line(e)}", file=sys.stderr)
        sys.exit(2)
    if validate is not None:
        run_reporting_errors(validate, cfg)
