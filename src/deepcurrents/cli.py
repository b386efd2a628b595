"""Shared behaviour of the entry scripts: the project's own errors are printed as one line, not a traceback."""

from __future__ import annotations

import sys

from deepcurrents.errors import DeepCurrentsError


def user_error_in(exc: BaseException) -> DeepCurrentsError | None:
    """The project's own error behind exc (Hydra wraps errors raised while instantiating), if any."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, DeepCurrentsError):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def run_reporting_errors(fn, *args, **kwargs):
    """Call fn; a `DeepCurrentsError` prints 'error: <message>' to stderr and exits with status 2."""
    try:
        return fn(*args, **kwargs)
    except Exception as e:
        err = user_error_in(e)
        if err is None:
            raise
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
