"""Typed configuration from YAML mappings: one generic parser for every settings dataclass.

A settings dataclass declares its keys as fields (type from the annotation, documentation and an
optional check in the metadata via `opt()`); `parse_dataclass(cls, mapping, where)` validates a
mapping against it and raises `ConfigError` naming the full key path of the first problem:
unknown keys, wrong types, non-finite numbers, failed checks.
"""
from __future__ import annotations

import dataclasses
import math
import re
import typing
from dataclasses import field
from types import UnionType
from collections.abc import Callable, Mapping
from typing import Any, Literal

class ConfigError(ValueError):
    """A configuration value is unusable; the message starts with the full key path."""


# --- field helpers -------------------------------------------------------------------------
# Each field carries its documentation and an optional check in its metadata; the generic
# parser below reads the type from the annotation, so adding a key is a one-line change.

Check = Callable[[Any], "str | None"]


def opt(default: Any, doc: str, check: Check | None = None) -> Any:
    if isinstance(default, (dict, list)):
        return field(default_factory=lambda: type(default)(default), metadata={"doc": doc, "check": check})
    return field(default=default, metadata={"doc": doc, "check": check})


def sub(cls: type, doc: str) -> Any:
    return field(default_factory=cls, metadata={"doc": doc, "check": None})


def gt(lo: float) -> Check:
    return lambda v: None if v > lo else f"must be > {lo:g}"


def ge(lo: float) -> Check:
    return lambda v: None if v >= lo else f"must be >= {lo:g}"


def between(lo: float, hi: float, lo_open: bool = False) -> Check:
    def check(v: float) -> str | None:
        ok = (v > lo if lo_open else v >= lo) and v <= hi
        return None if ok else f"must be in {'(' if lo_open else '['}{lo:g}, {hi:g}]"

    return check


# --- generic parsing ------------------------------------------------------------------------

_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def parse_dataclass(cls: type, d: Any, where: str) -> Any:
    if not isinstance(d, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(d).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in d:
        if key not in fields:
            known = ", ".join(fields)
            raise ConfigError(f"{where}.{key}: unknown key (known: {known})")
    hints = _hints(cls)
    values = {}
    for name, f in fields.items():
        if name not in d:
            continue
        path = f"{where}.{name}"
        value = _coerce(hints[name], d[name], path)
        check = f.metadata.get("check")
        if check is not None:
            problem = check(value)
            if problem:
                raise ConfigError(f"{path}: {problem}")
        values[name] = value
    return cls(**values)


#: Every float setting lies within these magnitudes (or is 0); each key may narrow its own range.
MAX_MAGNITUDE = 1e12
MIN_MAGNITUDE = 1e-12

_NUMERIC = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _number(v: Any, path: str) -> float:
    # PyYAML (YAML 1.1) reads 1e-3 as a string: accept numeric strings rather than puzzle users.
    if isinstance(v, str) and _NUMERIC.match(v.strip()):
        v = float(v)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"{path}: {v!r} is not a number")
    if not math.isfinite(v):
        raise ConfigError(f"{path}: {v!r} is not finite")
    if abs(v) > MAX_MAGNITUDE or 0 < abs(v) < MIN_MAGNITUDE:
        # No setting of a room, a radio or a filter lives out there; the arithmetic would overflow.
        raise ConfigError(f"{path}: {v!r} is beyond any plausible value (|x| in [{MIN_MAGNITUDE:g}, "
                          f"{MAX_MAGNITUDE:g}] or 0)")
    return float(v)


def _coerce(tp: Any, v: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return parse_dataclass(tp, {} if v is None else v, path)
    if tp is float:
        return _number(v, path)
    if tp is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConfigError(f"{path}: {v!r} is not an integer")
        return v
    if tp is bool:
        if not isinstance(v, bool):
            raise ConfigError(f"{path}: {v!r} is not true or false")
        return v
    if tp is str:
        if not isinstance(v, str):
            raise ConfigError(f"{path}: {v!r} is not a string")
        return v
    if origin is Literal:
        if v not in args or isinstance(v, bool):
            raise ConfigError(f"{path}: {v!r} is not one of {', '.join(map(str, args))}")
        return v
    if origin in (typing.Union, UnionType):
        # bool | Literal[...], int | None: try the members in order, report all choices.
        if v is None and type(None) in args:
            return None
        if bool in args and isinstance(v, bool):
            return v
        for member in args:
            if member is type(None) or member is bool:
                continue
            try:
                return _coerce(member, v, path)
            except ConfigError:
                pass
        choices = []
        for member in args:
            if typing.get_origin(member) is Literal:
                choices += [str(a) for a in typing.get_args(member)]
            elif member is type(None):
                choices.append("null")
            else:
                choices.append("true/false" if member is bool else member.__name__)
        raise ConfigError(f"{path}: {v!r} is not one of {', '.join(choices)}")
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        if v is None:
            return ()
        if not isinstance(v, (list, tuple)):
            raise ConfigError(f"{path}: expected a list")
        return tuple(_coerce(args[0], x, f"{path}[{i}]") for i, x in enumerate(v))
    if origin is tuple:
        if not isinstance(v, (list, tuple)) or len(v) != len(args):
            raise ConfigError(f"{path}: expected a list of {len(args)} numbers")
        return tuple(_coerce(a, x, f"{path}[{i}]") for i, (a, x) in enumerate(zip(args, v)))
    if origin is dict:
        if v is None:
            return {}
        if not isinstance(v, Mapping):
            raise ConfigError(f"{path}: expected a mapping, got {type(v).__name__}")
        kt, vt = args
        out = {}
        for k, x in v.items():
            key = _coerce(kt, k, f"{path}.{k}")
            out[key] = _coerce(vt, x, f"{path}.{k}")
        return out
    raise TypeError(f"config type {tp!r} of {path} is not supported")  # programming error


def to_plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.init}
    if isinstance(obj, tuple):
        return [to_plain(x) for x in obj]
    if isinstance(obj, dict):
        return {k: to_plain(x) for k, x in obj.items()}
    return obj


