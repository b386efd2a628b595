"""Evaluating a network without leaving it in the wrong mode: `eval_mode(module)` and the `evaluates` decorator.

Restores the module's training flag on the way out, exceptions included (a failed mesh extraction inside a
training callback must not leave the field in eval mode for the rest of the run).
"""

from __future__ import annotations

import functools
import inspect
from contextlib import contextmanager


@contextmanager
def eval_mode(module):
    """`module.eval()` inside the block, its previous training flag restored afterwards."""
    was_training = module.training
    module.eval()
    try:
        yield module
    finally:
        module.train(was_training)


def evaluates(argument: str = "field"):
    """Decorator: the call runs with its `argument` (a module, found by name) in `eval_mode`."""
    def wrap(fn):
        signature = inspect.signature(fn)

        @functools.wraps(fn)
        def call(*args, **kwargs):
            with eval_mode(signature.bind(*args, **kwargs).arguments[argument]):
                return fn(*args, **kwargs)
        return call
    return wrap
