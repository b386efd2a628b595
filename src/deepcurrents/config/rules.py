"""What a setting may be: one vocabulary for config values and for the scripts' key=value arguments.

A `Rule` checks a value that a config already holds (YAML-typed: `check(key, value)`) and parses a script
argument from its text (`parse(text)` → the value, or None). Both refuse with the same words (`allowed`), so a
bound is written once and reads the same wherever it is met:

    mesh.resolution=4: must be an integer >= 8          (a config value)
    resolution='4': must be an integer >= 8             (python src/evaluate.py resolution=4)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from deepcurrents.errors import ConfigError


def is_int(v) -> bool:
    """An integer that is not a bool (YAML's true is no count)."""
    return isinstance(v, int) and not isinstance(v, bool)


def is_number(v) -> bool:
    """A finite int or float that is not a bool."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def as_list(v) -> list | None:
    """A config list (a ListConfig or a tuple is a Sequence) as a list; None for anything else (a text too)."""
    return list(v) if isinstance(v, Sequence) and not isinstance(v, str) else None


def _number(text: str, cast):
    try:
        v = cast(text)
        return v if math.isfinite(v) else None
    except (TypeError, ValueError, OverflowError):  # an int beyond float range is no size of ours either
        return None


class Rule:
    """A kind of value. Subclasses say what passes (`ok`), how text becomes a value (`from_text`) and in words
    what is allowed (`allowed`)."""

    allowed: str = "a value"

    def ok(self, v) -> bool:
        raise NotImplementedError

    def from_text(self, text: str):
        return text

    def check(self, key: str, v) -> None:
        """`ConfigError` "key=value: must be <allowed>" unless v passes."""
        if not self.ok(v):
            raise ConfigError(f"{key}={v!r}: must be {self.allowed}")

    def parse(self, text: str):
        """The value a script argument's text stands for, or None if it is not of this kind."""
        v = self.from_text(text)
        return v if v is not None and self.ok(v) else None


@dataclass(frozen=True)
class Count(Rule):
    """An integer in [low, high] (high None: no upper bound); why: a note after the bound."""

    low: int = 1
    high: int | None = None
    why: str = ""

    @property
    def allowed(self) -> str:
        if self.high is None:
            words = {1: "a positive integer", 0: "a non-negative integer"}.get(self.low, f"an integer >= {self.low}")
        else:
            words = f"an integer in [{self.low}, {self.high}]"
        return words + (f" ({self.why})" if self.why else "")

    def ok(self, v) -> bool:
        return is_int(v) and v >= self.low and (self.high is None or v <= self.high)

    def from_text(self, text: str):
        return _number(text, int)


@dataclass(frozen=True)
class Number(Rule):
    """A finite number above `low` (strictly with `above`, else at least) and below `below` (exclusive) or up to
    `high`; why: a note after the bound."""

    low: float | None = None
    above: bool = False
    high: float | None = None
    below: float | None = None
    why: str = ""

    @property
    def allowed(self) -> str:
        if self.low == 0 and self.high is None and self.below is None:
            words = "a positive finite number" if self.above else "a non-negative finite number"
        elif self.low is None and self.high is None and self.below is None:
            words = "a finite number"
        else:
            opening = "(" if self.above else "["
            closing = f"{self.below:g})" if self.below is not None else f"{self.high:g}]"
            words = f"a number in {opening}{self.low:g}, {closing}"
        return words + (f" ({self.why})" if self.why else "")

    def ok(self, v) -> bool:
        if not is_number(v):
            return False
        if self.low is not None and (v <= self.low if self.above else v < self.low):
            return False
        return (self.high is None or v <= self.high) and (self.below is None or v < self.below)

    def from_text(self, text: str):
        return _number(text, float)


POSITIVE = Number(low=0, above=True)
NON_NEGATIVE = Number(low=0)
FINITE = Number()
FRACTION = Number(low=0, high=1)


@dataclass(frozen=True)
class Switch(Rule):
    """true or false only (a string such as "yes" would otherwise pass as true)."""

    allowed = "true or false"

    def ok(self, v) -> bool:
        return isinstance(v, bool)

    def from_text(self, text: str):
        return {"true": True, "false": False}.get(text.lower())


@dataclass(frozen=True)
class Choice(Rule):
    """One of a few names."""

    names: tuple[str, ...] = ()

    @property
    def allowed(self) -> str:
        return f"one of {', '.join(self.names)}"

    def ok(self, v) -> bool:
        return isinstance(v, str) and v in self.names


@dataclass(frozen=True)
class Pair(Rule):
    """Two finite numbers [lo, hi]: an interval (lo < hi) or, with `positive_range`, a range of a draw
    (0 < lo <= hi; lo = hi is a constant)."""

    positive_range: bool = False

    @property
    def allowed(self) -> str:
        return "[lo, hi] with 0 < lo <= hi" if self.positive_range else "[lo, hi] with lo < hi"

    def ok(self, v) -> bool:
        pair = as_list(v)
        if pair is None or len(pair) != 2 or not all(is_number(x) for x in pair):
            return False
        return 0 < pair[0] <= pair[1] if self.positive_range else pair[0] < pair[1]

    def from_text(self, text: str):
        return Numbers().from_text(text)


INTERVAL = Pair()
POSITIVE_RANGE = Pair(positive_range=True)


@dataclass(frozen=True)
class Numbers(Rule):
    """Comma-separated numbers (a script argument): a list of floats."""

    allowed = "comma-separated numbers"

    def ok(self, v) -> bool:
        return isinstance(v, list) and len(v) > 0 and all(is_number(x) for x in v)

    def from_text(self, text: str):
        vs = [_number(x, float) for x in text.split(",")] if text else []
        return vs if vs and None not in vs else None


@dataclass(frozen=True)
class Text(Rule):
    """A non-empty text (a path, a name)."""

    allowed = "a non-empty value"

    def ok(self, v) -> bool:
        return isinstance(v, str) and v != ""


class Maybe(Rule):
    """null, or a value of `rule`."""

    def __init__(self, rule: Rule):
        self.rule = rule

    @property
    def allowed(self) -> str:
        return f"{self.rule.allowed} or null"

    def ok(self, v) -> bool:
        return v is None or self.rule.ok(v)


TEXT = Text()
SWITCH = Switch()


@dataclass(frozen=True)
class Coordinates(Rule):
    """A point: `n` finite numbers."""

    n: int = 2

    @property
    def allowed(self) -> str:
        return f"[x, y{', z' if self.n == 3 else ''}]: {self.n} finite numbers"

    def ok(self, v) -> bool:
        items = as_list(v)
        return items is not None and len(items) == self.n and all(is_number(x) for x in items)


# Counts: samples, steps, units, layers, codes, cells (at least one).
COUNT = Count(1)
# Counts where 0 means "none" or "off" (Lightning: a refresh rate or checkpoint interval of 0 disables it).
COUNT0 = Count(0)
# Shares in [0, 1) of the samples drawn near Σ or Γ: all of them would leave the rest of U unsampled.
SHARE = Number(low=0, below=1, why="0: uniform sampling")
