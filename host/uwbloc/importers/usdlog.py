"""The Crazyflie's uSD-card event log, decoded (docs/usd-import.md).

The Micro SD card deck writes one binary file per logging session (crazyflie-firmware,
src/deck/drivers/src/usddeck.c, usdWriteTask), all little-endian:

    u8 0xBC | u16 version | u16 number of event types
    per type:  u16 id | name NUL | u16 number of variables | per variable "name(t)" NUL
    per event: u16 id | timestamp (version 1: u32 ms ticks, version 2: u64 us) | packed variables
    u32 CRC-32 (zlib's) of every byte before it

`t` is a Python struct letter. An event carries no length: its size comes from its type's
variables, so decoding stops at the first event whose type the header does not declare. A log
cut short (power lost before logging was stopped) or damaged keeps every event read before that
point; `UsdLog` says where the stream stopped and whether the CRC matched. `UsdLogError` is
raised only when no event can be read at all.
"""
from __future__ import annotations

import re
import struct
import zlib
from dataclasses import dataclass, field

MAGIC = 0xBC
#: format version -> bytes of an event's id and timestamp; microseconds per timestamp unit
EVENT_HEADER_BYTES = {1: 6, 2: 10}
TIMESTAMP_US = {1: 1000, 2: 1}
_TIMESTAMP_LETTER = {1: "I", 2: "Q"}
CRC_BYTES = 4
#: usddeck.c's id for the `on:fixedFrequency` pseudo-event (periodic logging, not an event trigger)
FIXED_FREQUENCY_ID = 0xFFFF
#: the struct letters that name a number, with their sizes in struct's standard ('<') mode.
#: The firmware writes B b H h I i f and e (fp16 event payloads).
VARIABLE_SIZES = {"b": 1, "B": 1, "?": 1, "h": 2, "H": 2, "e": 2, "i": 4, "I": 4, "l": 4, "L": 4,
                  "f": 4, "q": 8, "Q": 8, "d": 8}
#: How far back in time an event may be logged after the one before it. usddeck.c takes the
#: timestamp before it waits for the buffer's mutex, so tasks may interleave by microseconds;
#: a second is a damaged timestamp, which is dropped when the CRC does not vouch for the file.
REORDER_TOLERANCE_US = 1_000_000

_VARIABLE_SPEC = re.compile(r"(.*)\((.)\)", re.DOTALL)


class UsdLogError(ValueError):
    """The file is not a uSD-card event log, or not one event of it can be read."""


@dataclass(frozen=True)
class EventType:
    """One entry of the header's type table."""
    type_id: int
    name: str
    variables: tuple[str, ...]
    letters: str                    # struct letters, one per variable
    problem: str | None = None      # why its events cannot be decoded (a variable of unknown size)


@dataclass
class EventSeries:
    """The decoded events of one type, in file order."""
    kind: EventType
    t_us: list[int] = field(default_factory=list)
    values: list[tuple[float | int | bool, ...]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.t_us)

    def column(self, variable: str) -> list[float | int | bool] | None:
        """The values of one variable (None if the type has no such variable)."""
        if variable not in self.kind.variables:
            return None
        i = self.kind.variables.index(variable)
        return [row[i] for row in self.values]


@dataclass(frozen=True)
class UsdLog:
    version: int
    size: int                                  # bytes in the file
    types: tuple[EventType, ...]               # the header's table, in its order
    series: dict[int, EventSeries]             # type id -> its events (every id of the table)
    header_bytes: int
    events_read: int
    stopped_at: int                            # byte offset where event decoding ended
    stop_reason: str | None                    # None: the events end where the CRC begins
    crc_ok: bool                               # the last 4 bytes are the CRC-32 of the rest
    damaged_timestamps: int = 0                # events dropped for a timestamp out of time order

    def named(self, name: str) -> EventSeries | None:
        """The events of the type called `name` (the type ids differ between firmware builds)."""
        for s in self.series.values():
            if s.kind.name == name:
                return s
        return None

    @property
    def complete(self) -> bool:
        return self.crc_ok and self.stop_reason is None


def _parse_variable(spec: str) -> tuple[str, str, str | None]:
    m = _VARIABLE_SPEC.fullmatch(spec)
    if m is None:
        return spec, "", f"variable {spec!r} is not written as name(type)"
    name, letter = m.group(1), m.group(2)
    if letter not in VARIABLE_SIZES:
        return name, "", f"variable {spec!r} has type {letter!r}, which is not a number type"
    return name, letter, None


class _Reader:
    """The header's fields, read from the front of the file; running off its end is an error."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.pos = 0

    def u16(self, what: str) -> int:
        if self.pos + 2 > len(self.data):
            raise UsdLogError(f"the header is cut at byte {len(self.data)} (in {what}): no event can be read")
        v = self.data[self.pos] | self.data[self.pos + 1] << 8
        self.pos += 2
        return v

    def text(self, what: str) -> str:
        end = self.data.find(b"\0", self.pos)
        if end < 0:
            raise UsdLogError(f"the header is cut at byte {len(self.data)} (in {what}): no event can be read")
        s = self.data[self.pos:end].decode("utf-8", errors="replace")
        self.pos = end + 1
        return s


def _read_header(data: bytes) -> tuple[int, tuple[EventType, ...], int]:
    if not data:
        raise UsdLogError("empty file")
    if data[0] != MAGIC:
        raise UsdLogError(f"not a uSD-card event log (first byte 0x{data[0]:02X}, expected 0x{MAGIC:02X})")
    r = _Reader(data)
    r.pos = 1
    version = r.u16("the version")
    if version not in EVENT_HEADER_BYTES:
        raise UsdLogError(f"format version {version} is not one this reads "
                          f"({', '.join(map(str, EVENT_HEADER_BYTES))})")
    count = r.u16("the number of event types")
    types = []
    for k in range(count):
        where = f"event type {k + 1} of {count}"
        type_id = r.u16(where)
        name = r.text(where)
        where = f"event type {name!r}"
        n_vars = r.u16(where)
        names, letters, problem = [], [], None
        for _ in range(n_vars):
            var, letter, issue = _parse_variable(r.text(where))
            names.append(var)
            letters.append(letter)
            problem = problem or issue
        types.append(EventType(type_id, name, tuple(names), "".join(letters), problem))
    return version, tuple(types), r.pos


def _effective_types(types: tuple[EventType, ...]) -> dict[int, EventType]:
    """The layout each id's events are written with. usddeck.c writes a triggered event with the
    first configuration of its id (usddeckEventtriggerCallback stops at the first match), and the
    fixedFrequency event with the last `on:fixedFrequency` section (fixedFrequencyEventIdx)."""
    layout: dict[int, EventType] = {}
    for t in types:
        if t.type_id not in layout or t.type_id == FIXED_FREQUENCY_ID:
            layout[t.type_id] = t
    return layout


def decode(data: bytes) -> UsdLog:
    """Every event that can be read from the bytes of a uSD-card event log."""
    version, types, header_end = _read_header(data)
    layout = _effective_types(types)
    head = EVENT_HEADER_BYTES[version]
    scale = TIMESTAMP_US[version]
    structs = {tid: struct.Struct(f"<2x{_TIMESTAMP_LETTER[version]}{t.letters}")
               for tid, t in layout.items() if t.problem is None}
    series = {tid: EventSeries(t) for tid, t in layout.items()}
    order: list[tuple[int, int]] = []           # (type id, index in its series), in file order
    n, pos, reason = len(data), header_end, None
    while True:
        left = n - pos
        if left < head:
            if left != CRC_BYTES:
                after = f"{left} byte{'s' if left > 1 else ''} after" if left else "after"
                reason = f"the file ends {after} the last whole event (cut short, no CRC-32)"
            break
        tid = data[pos] | data[pos + 1] << 8
        kind = layout.get(tid)
        if kind is None:
            reason = f"unknown event type id {tid}"
            break
        rec = structs.get(tid)
        if rec is None:
            reason = f"event type {kind.name!r} cannot be decoded: {kind.problem}"
            break
        if rec.size > left:
            reason = f"the file ends inside a {kind.name} event ({left} of its {rec.size} bytes)"
            break
        t, *values = rec.unpack_from(data, pos)
        s = series[tid]
        order.append((tid, len(s.t_us)))
        s.t_us.append(t * scale)
        s.values.append(tuple(values))
        pos += rec.size
    stored_crc = int.from_bytes(data[-CRC_BYTES:], "little")
    crc_ok = n >= header_end + CRC_BYTES and zlib.crc32(data[:-CRC_BYTES]) == stored_crc
    damaged = 0 if crc_ok else _drop_out_of_order(series, order)
    return UsdLog(version, n, types, series, header_end, len(order) - damaged, pos, reason, crc_ok, damaged)


def _out_of_order(ts: list[int], tol: int) -> list[bool]:
    """Marks each timestamp that breaks the file's time order by more than `tol`: earlier than the
    last good one, or later than both of the next two (the last but one: later than the next,
    which agrees with the one before). Gaps forward in time are never damage."""
    n = len(ts)
    bad = [False] * n
    prev: int | None = None
    for i, t in enumerate(ts):
        if prev is not None and t < prev - tol:
            bad[i] = True
            continue
        if i + 1 < n and t > ts[i + 1] + tol:
            if i + 2 < n:
                too_late = t > ts[i + 2] + tol
            else:
                too_late = prev is None or ts[i + 1] >= prev - tol
            if too_late:
                bad[i] = True
                continue
        prev = t
    return bad


def _drop_out_of_order(series: dict[int, EventSeries], order: list[tuple[int, int]]) -> int:
    """A damaged file's wild timestamps (a flipped bit) would stretch every time axis: drop them."""
    ts = [series[tid].t_us[k] for tid, k in order]
    bad = _out_of_order(ts, REORDER_TOLERANCE_US)
    if not any(bad):
        return 0
    drop: dict[int, set[int]] = {}
    for (tid, k), b in zip(order, bad):
        if b:
            drop.setdefault(tid, set()).add(k)
    for tid, ks in drop.items():
        s = series[tid]
        s.t_us = [t for k, t in enumerate(s.t_us) if k not in ks]
        s.values = [v for k, v in enumerate(s.values) if k not in ks]
    return sum(bad)
