"""Shared behaviour of the entry scripts: the project's own errors are printed as one line, not a traceback."""

from __future__ import annotations

import sys
from pathlib import Path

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

    In a multirun the job's error is also written to <job dir>/error.txt and re-raised instead of exiting,
    so that Hydra finishes the other jobs of the sweep (their results survive) and then reports the failure.
    """
    try:
        return fn(*args, **kwargs)
    except Exception as e:
        multirun, job_dir = _hydra_job_dir()
        err = user_error_in(e)
        message = f"{type(err or e).__name__}: {err or e}"
        if job_dir is not None and multirun:
            (job_dir / "error.txt").write_text(message + "\n")
        if err is None or multirun:
            raise
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


def parse_key_values(argv: list[str], keys: tuple[str, ...], required: tuple[str, ...], usage: str) -> dict:
    """`key=value` arguments of the checkpoint tools (evaluate, interpolate, fit_shape) → dict of strings.

    Unknown keys and missing required ones raise `ConfigError` with the usage line.
    """
    args = {}
    for a in argv:
        key, sep, value = a.partition("=")
        if not sep or key not in keys:
            raise ConfigError(f"unknown argument {a!r}; use key=value with key in {', '.join(keys)}")
        args[key] = value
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
