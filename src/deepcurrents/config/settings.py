"""Typed settings: dataclasses whose fields carry their default and their `Rule`, written once.

`setting(default, rule)` declares a field; `check_fields(cls, prefix, node)` checks a config node against the
class (an unknown key is refused with the nearest known one, each value with its field's rule);
`argument_rules(cls)` gives the rules of its fields to a script's key=value parser; `defaults(cls)` the mapping
that the Hydra ConfigStore composes (`deepcurrents.config.store`).
"""

from __future__ import annotations

import difflib
from dataclasses import asdict, field, fields, replace
from typing import ClassVar

from deepcurrents.config.rules import Rule, as_list
from deepcurrents.errors import ConfigError


def setting(default, rule: Rule, doc: str = ""):
    """A dataclass field with its default and the rule its values must follow (doc: what it is, in a line)."""
    return field(default=default, metadata={"rule": rule, "doc": doc})


def rules_of(cls) -> dict[str, Rule]:
    """{field name: rule} of a settings class."""
    return {f.name: f.metadata["rule"] for f in fields(cls) if "rule" in f.metadata}


def argument_rules(cls, *names: str) -> dict[str, Rule]:
    """The rules of the named fields (all when none are named), for `cli.parse_key_values`."""
    rules = rules_of(cls)
    return {n: rules[n] for n in (names or rules)}


def defaults(cls) -> dict:
    """The defaults of a settings class as a plain mapping (every field has one)."""
    return asdict(cls())


def unknown_key(prefix: str, key: str, known) -> ConfigError:
    """The one-line refusal of a key no settings class has, with the nearest known ones."""
    near = difflib.get_close_matches(key, list(known), n=1)
    hint = f"; did you mean {prefix}{near[0]}?" if near else ""
    return ConfigError(f"{prefix}{key}: unknown setting{hint} (known: {', '.join(sorted(known))})")


def check_fields(cls, prefix: str, node, skip: tuple[str, ...] = ()) -> None:
    """Refuse (`ConfigError`, one line) the first key of `node` that `cls` does not have and the first value that
    breaks its field's rule; prefix: the node's dotted path with its dot ("mesh."); skip: fields checked elsewhere."""
    rules = rules_of(cls)
    for key in node:
        if key not in rules:
            raise unknown_key(prefix, key, rules)
    for key, rule in rules.items():
        if key in node and key not in skip:
            rule.check(prefix + key, node[key])


def check_instance(obj, prefix: str = "") -> None:
    """Check a settings instance built in code (its `__post_init__`): each field against its rule."""
    for name, rule in rules_of(type(obj)).items():
        rule.check(prefix + name, getattr(obj, name))


def as_tuple(v):
    """A list value (or a ListConfig, or nested lists) as tuples, so that frozen settings hash and compare."""
    items = as_list(v)
    return v if items is None else tuple(as_tuple(i) for i in items)


class TypedSettings:
    """What a frozen settings dataclass of one config group shares (`MeshSettings`, the `eval:` classes): checked
    when built, read from a config mapping, copied with changes. `prefix`: the group's dotted path with its dot."""

    prefix: ClassVar[str] = ""

    def __post_init__(self):
        check_instance(self, self.prefix)

    @classmethod
    def from_config(cls, node=None, **overrides):
        """From the group's mapping (missing keys: the defaults), then `overrides` (None values ignored); an
        unknown key or a value its rule refuses is one `ConfigError`."""
        given = {**dict(node or {}), **{k: v for k, v in overrides.items() if v is not None}}
        check_fields(cls, cls.prefix, given)
        return cls(**{k: as_tuple(v) for k, v in given.items()})

    def with_(self, **changes):
        """A copy with `changes` (None values ignored)."""
        return replace(self, **{k: as_tuple(v) for k, v in changes.items() if v is not None})

    def as_dict(self) -> dict:
        return asdict(self)
