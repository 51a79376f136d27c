"""Generic helpers for frozen-dataclass configuration.

Every configuration class is a frozen dataclass whose defaults are the
paper's values. :func:`check_range` is called from ``__post_init__`` to reject
out-of-range values; :func:`from_mapping` builds a (nested) dataclass from a
TOML mapping and rejects unknown keys, naming the dotted key path.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, TypeVar

from avp_sumo.basetypes import ConfigError, check_bool, check_int, check_range

__all__ = ["check_bool", "check_int", "check_range", "from_mapping", "parse_sumo_bool", "to_mapping"]

T = TypeVar("T")


#: SUMO's spellings of a boolean (``StringUtils::toBool``, any case)
SUMO_TRUE = frozenset({"true", "1", "yes", "on", "x"})
SUMO_FALSE = frozenset({"false", "0", "no", "off", "-"})


def parse_sumo_bool(text: str) -> bool | None:
    """A SUMO boolean attribute or param value (true/false, 1/0, yes/no, on/off, x/-; any case,
    surrounding blanks ignored); None when ``text`` is none of them."""
    t = text.strip().lower()
    if t in SUMO_TRUE:
        return True
    if t in SUMO_FALSE:
        return False
    return None


def from_mapping(cls: type[T], data: dict[str, Any], prefix: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, recursing into nested dataclasses.

    Unknown keys and wrong types raise :class:`ConfigError` naming the dotted key.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"[{prefix.rstrip('.') or 'root'}] must be a table, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key not in fields:
            known = ", ".join(sorted(fields))
            raise ConfigError(f"unknown configuration key '{prefix}{key}' (known: {known})")
        ftype = hints[key]
        if dataclasses.is_dataclass(ftype):
            kwargs[key] = from_mapping(ftype, value, f"{prefix}{key}.")  # type: ignore[arg-type]
            continue
        kwargs[key] = _coerce(value, ftype, f"{prefix}{key}")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"invalid value in [{prefix.rstrip('.') or 'root'}]: {exc}") from None


def _coerce(value: Any, ftype: Any, key: str) -> Any:
    origin = typing.get_origin(ftype)
    if ftype is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"configuration key '{key}' must be a number, got {value!r}")
        return float(value)
    if ftype is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"configuration key '{key}' must be an integer, got {value!r}")
        return value
    if ftype is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"configuration key '{key}' must be true or false, got {value!r}")
        return value
    if ftype is str:
        if not isinstance(value, str):
            raise ConfigError(f"configuration key '{key}' must be a string, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, list):
            raise ConfigError(f"configuration key '{key}' must be an array, got {value!r}")
        args = typing.get_args(ftype)
        inner = args[0] if args else float
        return tuple(_coerce(v, inner, key) for v in value)
    if origin is typing.Literal:
        if value not in typing.get_args(ftype):
            raise ConfigError(f"configuration key '{key}' must be one of {typing.get_args(ftype)}, got {value!r}")
        return value
    return value


def to_mapping(obj: Any) -> Any:
    """The inverse of :func:`from_mapping`: a plain dict (tuples become lists)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [to_mapping(v) for v in obj]
    return obj
