"""The simulated Crazyflie's log variables and parameters, and their tables of contents (TOCs).

cflib learns what a Crazyflie can log and set from two TOCs, one entry per variable:
[type byte][group]\\0[name]\\0, fetched by index. It caches a TOC under the 32-bit CRC the
Crazyflie reports, so the CRC must change whenever an entry does: here it is a CRC-32 over each
entry's kind, type and name (the firmware chains its own; cflib only compares them).
"""
from __future__ import annotations

import math
import re
import struct
import zlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

#: Log variable types: C name -> (type id in the log TOC and log blocks, struct format).
LOG_TYPES: dict[str, tuple[int, str]] = {
    "uint8_t": (0x01, "<B"), "uint16_t": (0x02, "<H"), "uint32_t": (0x03, "<I"),
    "int8_t": (0x04, "<b"), "int16_t": (0x05, "<h"), "int32_t": (0x06, "<i"),
    "float": (0x07, "<f"), "FP16": (0x08, "<e"),
}
LOG_FORMATS: dict[int, str] = {tid: fmt for tid, fmt in LOG_TYPES.values()}

#: Parameter types: C name -> (type byte in the param TOC, struct format).
PARAM_TYPES: dict[str, tuple[int, str]] = {
    "uint8_t": (0x08, "<B"), "uint16_t": (0x09, "<H"), "uint32_t": (0x0A, "<I"),
    "int8_t": (0x00, "<b"), "int16_t": (0x01, "<h"), "int32_t": (0x02, "<i"),
    "float": (0x06, "<f"),
}
PARAM_READ_ONLY = 0x40

#: A TOC item reply is [cmd][id: 2][type][group]\0[name]\0 in 30 bytes, so group + name <= 24.
MAX_NAME_CHARS = 24

Getter = Callable[[], float]
Setter = Callable[[float], None]


def split_name(name: str) -> tuple[str, str]:
    """'group.name' -> (group, name), checked against what a TOC entry can carry."""
    m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)", name)
    if not m:
        raise ValueError(f"variable name {name!r} must be 'group.name' (letters, digits, _)")
    group, var = m.group(1), m.group(2)
    if len(group) + len(var) > MAX_NAME_CHARS:
        raise ValueError(f"variable name {name!r} is too long: group and name together may have "
                         f"{MAX_NAME_CHARS} characters")
    return group, var


@dataclass(frozen=True)
class LogVar:
    """A loggable variable: get() is called (on the server thread) each time a log block sends it."""

    name: str
    get: Getter
    ctype: str = "float"

    def __post_init__(self) -> None:
        split_name(self.name)
        if self.ctype not in LOG_TYPES:
            raise ValueError(f"log variable {self.name}: type {self.ctype!r} is not one of {', '.join(LOG_TYPES)}")


@dataclass(frozen=True)
class ParamVar:
    """A parameter; set=None makes it read-only. set may raise ValueError to refuse a value
    (the Crazyflie then reports the unchanged value back)."""

    name: str
    get: Getter
    set: Setter | None = None
    ctype: str = "float"

    def __post_init__(self) -> None:
        split_name(self.name)
        if self.ctype not in PARAM_TYPES:
            raise ValueError(f"parameter {self.name}: type {self.ctype!r} is not one of {', '.join(PARAM_TYPES)}")


def pack_value(fmt: str, value: float) -> bytes:
    """value in the wire format `fmt`, converted the way C assignment would (truncate floats,
    wrap integers), so a getter returning a float for an integer variable never breaks a block."""
    code = fmt[-1]
    if code in "fe":
        v = float(value)
        if code == "e" and math.isfinite(v) and abs(v) > 65504.0:
            v = math.copysign(math.inf, v)  # FP16 overflows to infinity, as a cast would
        return struct.pack(fmt, v)
    v = float(value)
    n = int(v) if math.isfinite(v) else 0
    bits = struct.calcsize(fmt) * 8
    n &= (1 << bits) - 1
    if code.islower() and n >= 1 << (bits - 1):
        n -= 1 << bits
    return struct.pack(fmt, n)


def unpack_value(fmt: str, data: bytes) -> float:
    (v,) = struct.unpack(fmt, data)
    return float(v)


class Toc:
    """One TOC: entries by index, the item payloads cflib asks for, and the cache key."""

    def __init__(self, kind: str, entries: list[tuple[str, int]]) -> None:
        """entries: (group.name, type byte) in TOC order."""
        seen: set[str] = set()
        self.items: list[bytes] = []
        crc = zlib.crc32(kind.encode())
        for name, type_byte in entries:
            if name in seen:
                raise ValueError(f"{kind} variable {name} is defined twice")
            seen.add(name)
            group, var = split_name(name)
            item = bytes([type_byte]) + group.encode() + b"\0" + var.encode() + b"\0"
            self.items.append(item)
            crc = zlib.crc32(item, crc)
        self.crc = crc & 0xFFFFFFFF

    def __len__(self) -> int:
        return len(self.items)


def log_vars_from(source: Mapping[str, Getter] | Iterable[LogVar]) -> list[LogVar]:
    """Accept either a name -> getter mapping (float variables) or LogVar objects."""
    if isinstance(source, Mapping):
        return [LogVar(name, get) for name, get in source.items()]
    out = list(source)
    for v in out:
        if not isinstance(v, LogVar):
            raise TypeError(f"log variables must be LogVar objects or a name -> getter mapping, not {type(v).__name__}")
    return out
