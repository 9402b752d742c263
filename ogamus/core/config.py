"""One serialisation for every frozen config dataclass: to and from JSON-able dicts, checked on the way in.

``config_to_dict`` writes every field (nested config dataclasses as dicts, mappings as dicts, tuples as
lists); ``config_from_dict`` is its inverse: missing fields take their defaults, unknown keys are one
``ConfigError`` that names them and the known ones, nested configs are rebuilt from their declared type, and
the class's own ``__post_init__`` checks the values. A class that wants its dicts versioned sets
``CONFIG_FORMAT`` (``"name/N"``): ``to_dict`` writes it under ``"format"`` and ``from_dict`` refuses another.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Iterable, Mapping
from typing import Any, TypeVar

from ogamus.core.errors import ConfigError

T = TypeVar("T")
FORMAT_KEY = "format"


def config_to_dict(config: Any) -> dict[str, Any]:
    """Every field of the dataclass instance ``config``, JSON-able."""
    if not dataclasses.is_dataclass(config) or isinstance(config, type):
        raise TypeError(f"expected a dataclass instance, got {type(config).__name__}")
    out: dict[str, Any] = {}
    version = getattr(type(config), "CONFIG_FORMAT", None)
    if version is not None:
        out[FORMAT_KEY] = version
    for f in dataclasses.fields(config):
        out[f.name] = _plain(getattr(config, f.name))
    return out


def config_from_dict(cls: type[T], data: Mapping[str, Any], where: str = "", *,
                     ignore: Iterable[str] = ()) -> T:
    """``cls`` from ``data`` (``config_to_dict``'s shape); ``ignore``: keys derived from the fields, skipped."""
    where = where or cls.__name__
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping of {cls.__name__}'s fields, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    version = getattr(cls, "CONFIG_FORMAT", None)
    found = data.get(FORMAT_KEY)
    if found is not None and version is not None and found != version:
        raise ConfigError(f"{where}: a {cls.__name__} of format {found!r}; this code reads {version!r}")
    skipped = {FORMAT_KEY, *ignore}
    unknown = sorted(k for k in data if k not in fields and k not in skipped)
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; {cls.__name__} has {sorted(fields)}")
    values = {name: _typed(hints[name], data[name], f"{where}.{name}") for name in fields if name in data}
    try:
        return cls(**values)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from exc


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return config_to_dict(value)
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def _typed(hint: Any, value: Any, where: str) -> Any:
    """``value`` as the field's declared type: nested configs rebuilt, lists back to tuples."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None or len(options) != 1:
            return value
        return _typed(options[0], value, where)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return value if isinstance(value, hint) else config_from_dict(hint, value, where)
    if (origin is tuple or hint is tuple) and isinstance(value, list):
        return tuple(value)
    return value
