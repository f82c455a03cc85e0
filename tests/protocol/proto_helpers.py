"""Shared by the protocol tests and by the sanitized subprocess (asan_driver.py): paths, the
golden vectors, and conversions between golden values, dataclasses and cffi structs."""
from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import sys
from pathlib import Path
from types import ModuleType
from collections.abc import Callable
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
PROTOCOL = ROOT / "protocol"
SPEC = PROTOCOL / "uwbloc.yaml"
GOLDEN = PROTOCOL / "golden_vectors.json"
INCLUDE = ROOT / "firmware" / "common" / "include"
SRC = ROOT / "firmware" / "common" / "src"
BUILD_PY = ROOT / "host" / "uwbloc" / "core" / "_build.py"
STRICT = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow"]
ARM = ["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]

if str(PROTOCOL) not in sys.path:
    sys.path.insert(0, str(PROTOCOL))  # the generator package, uwbloc_gen


def golden() -> dict[str, Any]:
    return json.loads(GOLDEN.read_text(encoding="utf-8"))


def load_build_module() -> ModuleType:
    """host/uwbloc/core/_build.py from the work tree (an installed copy does not know the repo)."""
    spec = importlib.util.spec_from_file_location("uwbloc_build_for_tests", BUILD_PY)
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# --------------------------------------------------------------------------------------------
# golden values (nested dicts/lists of ints and floats) <-> dataclasses


def to_dataclass(cls: type, values: dict[str, Any]) -> Any:
    kwargs = {}
    for f in dataclasses.fields(cls):
        v, d = values[f.name], f.default
        if isinstance(d, tuple):
            v = tuple(to_dataclass(type(d[0]), x) for x in v) if dataclasses.is_dataclass(d[0]) else tuple(v)
        elif dataclasses.is_dataclass(d):
            v = to_dataclass(type(d), v)
        kwargs[f.name] = v
    return cls(**kwargs)


def from_dataclass(obj: Any) -> dict[str, Any]:
    def plain(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            return from_dataclass(v)
        if isinstance(v, tuple):
            return [plain(x) for x in v]
        return float(v) if isinstance(v, float) else int(v)

    return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}


# --------------------------------------------------------------------------------------------
# golden values <-> cffi structs


def c_fill(cs: Any, values: dict[str, Any]) -> None:
    for name, v in values.items():
        if isinstance(v, dict):
            c_fill(getattr(cs, name), v)
        elif isinstance(v, list):
            arr = getattr(cs, name)
            for i, x in enumerate(v):
                if isinstance(x, dict):
                    c_fill(arr[i], x)
                else:
                    arr[i] = x
        else:
            setattr(cs, name, v)


def c_values(cs: Any, cls: type) -> dict[str, Any]:
    """Read a cffi struct into golden-style values, guided by the dataclass `cls`."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        v, d = getattr(cs, f.name), f.default
        if isinstance(d, tuple):
            out[f.name] = ([c_values(v[i], type(d[0])) for i in range(len(d))] if dataclasses.is_dataclass(d[0])
                           else [v[i] for i in range(len(d))])
        elif dataclasses.is_dataclass(d):
            out[f.name] = c_values(v, type(d))
        else:
            out[f.name] = v
    return out


def same_values(a: Any, b: Any) -> bool:
    """Equality where NaN equals NaN (decoded floats may be any NaN)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same_values(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(same_values(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return bool(a == b)


# --------------------------------------------------------------------------------------------
# The same decode through C and through Python, reduced to (code, values)


def c_decode(ffi: Any, lib: Any, name: str, cls: type, data: bytes) -> tuple[int, dict[str, Any] | None]:
    m = ffi.new(f"struct proto_{name} *")
    buf = ffi.new("uint8_t[]", max(len(data), 1))  # exactly sized: a sanitizer sees any overread
    ffi.memmove(buf, data, len(data))
    rc = getattr(lib, f"proto_{name}_decode")(m, buf, len(data))
    return rc, (c_values(m, cls) if rc == 0 else None)


def c_decode_link(ffi: Any, lib: Any, link: str, classes: dict[int, type],
                  data: bytes) -> tuple[int, dict[str, Any] | None]:
    """What firmware does with a frame of unknown type: peek the type, then decode."""
    buf = ffi.new("uint8_t[]", max(len(data), 1))
    ffi.memmove(buf, data, len(data))
    t = getattr(lib, f"proto_{link}_peek_type")(buf, len(data))
    if t < 0:
        return t, None
    if getattr(lib, f"proto_{link}_message_size")(t) < 0:
        return int(lib.UWBLOC_ERR_TYPE), None
    cls = classes[t]
    return c_decode(ffi, lib, cls.NAME, cls, data)  # type: ignore[attr-defined]


def py_decode(fn: Callable[[bytes], Any], data: bytes, error: type) -> tuple[int, dict[str, Any] | None]:
    """Decode with Python; anything but ProtocolError propagates and fails the caller."""
    try:
        obj = fn(data)
    except error as exc:
        return int(exc.code), None  # type: ignore[attr-defined]
    return 0, from_dataclass(obj)


def mutations(data: bytes, rnd: Any) -> list[bytes]:
    """Truncated, extended, bit-flipped and type-changed variants of a valid message."""
    out = [data[:k] for k in range(len(data))]
    out += [data + bytes(rnd.randrange(256) for _ in range(k)) for k in (1, 2, 7)]
    for _ in range(8):
        b = bytearray(data)
        b[rnd.randrange(len(b))] ^= 1 << rnd.randrange(8)
        out.append(bytes(b))
    return out
