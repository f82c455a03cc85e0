"""The uSD-card event log decoder against logs written as the firmware writes them (usd_encoder),
cut at every byte, with every bit flipped, fuzzed, and against what the format's reference decoder
(crazyflie-firmware tools/usdlog/cfusdlog.py, `decode`) does with the same bytes.

The reference's behaviour is derived from reading its code, not by running it:
- it checks byte 0 is 0xBC, else prints "Unsupported format!" and returns None;
- it compares zlib.crc32(data[:-4]) with data[-4:] and on a mismatch only prints a warning;
- it accepts versions 1 (u32 timestamp: FreeRTOS ticks, ms) and 2 (u64 us, returned / 1000 as ms),
  else prints "Unsupported version!" and returns None;
- it decodes events `while idx < len(data) - 4`, slicing each event's bytes without bounds, so
  an event cut short raises struct.error, an id the header does not declare raises KeyError,
  and nothing is returned in either case;
- a variable "name(t)" is split as name = s[:-3], type = s[-2];
- a type id declared twice is decoded with its last declaration (a dict overwritten);
- event types without events are removed from the result.
We match it on every input it decodes, and deliberately differ where it raises: we keep every
event before the damage, and say where decoding stopped and whether the CRC matched. For a type id
declared twice we use the first declaration, which is the one the firmware writes events with
(usddeck.c usddeckEventtriggerCallback stops at the first match), except for fixedFrequency,
written with its last declaration (fixedFrequencyEventIdx), where both agree.
"""
from __future__ import annotations

import struct
import zlib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwbloc.cli.import_cmd import report
from uwbloc.importers.usd_files import tables
from uwbloc.importers.usdlog import UsdLog, UsdLogError, decode

from .usd_encoder import (EST_ACCELERATION, EST_DISTANCE, EST_GYROSCOPE, EST_POSE, EST_TDOA, EST_TOF,
                          FIXED_FREQUENCY, EventConfig, LogWriter, float32)

Event = tuple[str, int, tuple[float | int | bool, ...]]   # (type name, t_us, values)

ALL_TYPES = EventConfig(9, "allTypes", (("u8", "B"), ("i8", "b"), ("u16", "H"), ("i16", "h")),
                        (("g.u32", "I"), ("g.i32", "i"), ("g.f", "f"), ("g.half", "e")))


def small_log() -> tuple[bytes, LogWriter, list[Event]]:
    """A flight's worth of event kinds in 17 events; returns the bytes, the writer (offsets) and
    the events as (name, t_us, values) in file order, with the values as stored (float32)."""
    w = LogWriter([EST_DISTANCE, EST_TDOA, EST_POSE, EST_ACCELERATION, EST_GYROSCOPE, EST_TOF, FIXED_FREQUENCY])
    events: list[Event] = []
    t = 1_500_000

    def add(cfg: EventConfig, *values: float | int) -> None:
        w.event(cfg, t, *values)
        stored = tuple(float32(v) if c == "f" else v for v, c in zip(values, cfg.letters))
        events.append((cfg.name, t, stored))

    for k in range(3):
        add(EST_DISTANCE, k, 2.0 + 0.25 * k)
        t += 2_000
        add(EST_TDOA, k, k + 1, -0.5 + 0.1 * k)
        t += 1_000
        add(EST_POSE, 1.0 + k, 2.0, 0.5, 0.0, 0.0, 0.0, 1.0)
        t += 1_003
        add(EST_ACCELERATION, 0.01 * k, -0.02, 1.0)
        add(EST_GYROSCOPE, 0.5 * k, -0.25, 3.0)
        t += 997
    add(EST_TOF, 812)
    add(FIXED_FREQUENCY, 1.0, 2.0, 3.0)
    return w.finish(), w, events


def decoded(log: UsdLog) -> list[Event]:
    """The decoded events as (name, t_us, values), in time order (file order for equal times)."""
    out = [(s.kind.name, t, v) for s in log.series.values() for t, v in zip(s.t_us, s.values)]
    return sorted(out, key=lambda e: e[1])


def in_time_order(events: list[Event]) -> list[Event]:
    return sorted(events, key=lambda e: e[1])


def test_bytes_are_the_firmwares_layout() -> None:
    """One estDistance event, written out by hand from usddeck.c: little-endian u16/u64/f32,
    "name(t)" plus NUL per variable, the payload's variables first, CRC-32 last."""
    w = LogWriter([EST_DISTANCE])
    w.event(EST_DISTANCE, 1_000_000, 0, 2.5)
    body = (b"\xbc" + b"\x02\x00" + b"\x01\x00"
            + b"\x06\x00" + b"estDistance\x00" + b"\x02\x00" + b"id(B)\x00" + b"distance(f)\x00"
            + b"\x06\x00" + bytes.fromhex("40420f0000000000") + b"\x00" + bytes.fromhex("00002040"))
    assert w.finish() == body + zlib.crc32(body).to_bytes(4, "little")
    log = decode(w.finish())
    assert log.complete and log.events_read == 1 and log.version == 2
    s = log.named("estDistance")
    assert s is not None and s.kind.variables == ("id", "distance") and s.kind.type_id == 6
    assert s.t_us == [1_000_000] and s.values == [(0, 2.5)]


def test_round_trip_every_variable_type() -> None:
    w = LogWriter([ALL_TYPES, EST_DISTANCE])
    rows = [(255, -128, 65535, -32768, 2**32 - 1, -2**31, 1.5e-3, 0.333251953125),
            (0, 127, 0, 32767, 0, 2**31 - 1, -7.25, -65504.0)]
    for k, row in enumerate(rows):
        w.event(ALL_TYPES, 10 + k, *row)
    log = decode(w.finish())
    assert log.complete and log.events_read == 2
    s = log.named("allTypes")
    assert s is not None
    assert s.kind.variables == ("u8", "i8", "u16", "i16", "g.u32", "g.i32", "g.f", "g.half")
    assert s.t_us == [10, 11]
    assert s.values == [tuple(float32(v) if i == 6 else v for i, v in enumerate(r)) for r in rows]
    empty = log.named("estDistance")
    assert empty is not None and len(empty) == 0


def test_version_1_counts_milliseconds() -> None:
    w = LogWriter([EST_DISTANCE], version=1)
    w.event(EST_DISTANCE, 12_345_000, 3, 1.0)
    w.event(EST_DISTANCE, 12_346_000, 4, 2.0)
    log = decode(w.finish())
    assert log.complete and log.version == 1
    s = log.named("estDistance")
    assert s is not None and s.t_us == [12_345_000, 12_346_000]  # the reference returns 12345, 12346 (ms)


def test_a_whole_log_decodes_as_the_reference_does() -> None:
    data, _, events = small_log()
    log = decode(data)
    assert log.complete and log.stopped_at == len(data) - 4
    assert decoded(log) == in_time_order(events)
    # the reference's dict: event name -> variable -> values, "timestamp" in ms (version 2: us / 1000)
    reference: dict[str, dict[str, list[float | int]]] = {}
    for name, t, values in events:
        cfg = next(c for c in (EST_DISTANCE, EST_TDOA, EST_POSE, EST_ACCELERATION, EST_GYROSCOPE, EST_TOF,
                               FIXED_FREQUENCY) if c.name == name)
        d = reference.setdefault(name, {"timestamp": []})
        d["timestamp"].append(t / 1000.0)
        for (var, _), v in zip(cfg.payload + cfg.logvars, values):
            d.setdefault(var, []).append(v)
    ours = {}
    for s in log.series.values():
        if len(s):  # the reference drops types without events
            ours[s.kind.name] = {"timestamp": [t / 1000.0 for t in s.t_us],
                                 **{v: s.column(v) for v in s.kind.variables}}
    assert ours == reference


def reference_outcome(cut: int, header_end: int, event_ends: list[int]) -> int | str:
    """What the reference decoder does with the first `cut` bytes of a log: the number of events
    it returns, or the exception it raises (see the module's docstring)."""
    if cut == 0:
        return "IndexError"                      # data[0]
    if cut < 5:
        return "struct.error"                    # the CRC's or the version's unpack on too few bytes
    if cut < header_end:
        return "IndexError or struct.error"      # _get_name runs off the end, or a u16 is short
    complete = sum(1 for e in event_ends if e <= cut)
    next_start = event_ends[complete - 1] if complete else header_end
    # the loop runs while idx < cut - 4 and slices the next event: past the cut it raises
    return complete if next_start >= cut - 4 else "struct.error"


def test_a_cut_at_every_byte_keeps_the_events_before_it() -> None:
    data, w, events = small_log()
    ends = w.event_ends
    reference_returns = 0
    for cut in range(len(data) + 1):
        piece = data[:cut]
        expected = reference_outcome(cut, w.header_end, ends)
        if cut < w.header_end:
            with pytest.raises(UsdLogError):
                decode(piece)
            assert isinstance(expected, str)
            continue
        log = decode(piece)
        whole = sum(1 for e in ends if e <= cut)
        assert log.events_read == whole, cut
        assert decoded(log) == in_time_order(events[:whole]), cut
        assert log.stopped_at == (ends[whole - 1] if whole else w.header_end)
        assert log.crc_ok == (cut == len(data))
        # 4 bytes after the last whole event are read as the CRC; anything else is a cut
        assert (log.stop_reason is None) == (cut - log.stopped_at == 4), (cut, log.stop_reason)
        if isinstance(expected, int):
            reference_returns += 1
            assert expected == whole  # where the reference returns, it returns what we keep
    # the reference returns on 5 cuts per boundary (0-4 bytes past the header or an event), raises on
    # every other cut; we keep the events before the cut on all of them
    assert reference_returns == 5 * (len(ends) + 1)


def test_every_bit_flip_is_caught_by_the_crc() -> None:
    data, w, events = small_log()
    starts = [w.header_end] + w.event_ends[:-1]
    for byte in range(len(data)):
        for bit in range(8):
            damaged = bytearray(data)
            damaged[byte] ^= 1 << bit
            try:
                log = decode(bytes(damaged))
            except UsdLogError:
                assert byte < w.header_end  # only a damaged header can make the log unreadable
                continue
            assert not log.crc_ok, (byte, bit)  # CRC-32 catches every single-bit error
            if byte < w.header_end:
                continue
            k = max(i for i, s in enumerate(starts) if s <= byte) if byte < w.event_ends[-1] else len(events)
            got = decoded(log)
            assert all(e in got for e in events[:k]), (byte, bit)  # every event before the damage is intact
            if k == len(events):      # in the CRC: nothing lost
                assert got == in_time_order(events)
                continue
            offset = byte - starts[k]
            others = in_time_order(events[:k] + events[k + 1:])
            if 2 <= offset < 10:      # a timestamp: that event moves in time, or is dropped as damaged
                if len(got) == len(events) - 1:
                    assert got == others and log.damaged_timestamps == 1, (byte, bit)
                    continue
                assert log.damaged_timestamps == 0
                name, t, values = events[k]
                moved = [e for e in got if e[0] == name and e[2] == values and e[1] != t]
                assert len(moved) == 1, (byte, bit)
                got.remove(moved[0])
                assert got == others
            elif offset >= 10:        # a value: the same events, one value changed
                assert log.stop_reason is None and len(got) == len(events)
                assert [e[:2] for e in got] == [e[:2] for e in in_time_order(events)]
                assert sum(a != b for a, b in zip(got, in_time_order(events))) <= 1


def test_a_wild_timestamp_is_dropped_only_when_the_crc_fails() -> None:
    w = LogWriter([EST_DISTANCE])
    stamps = [1_000_000, 1_010_000, 2**40, 1_030_000, 1_040_000, 5, 1_060_000]
    for k, t in enumerate(stamps):
        w.event(EST_DISTANCE, t, k, 1.0)
    intact = decode(w.finish())
    assert intact.crc_ok and intact.events_read == 7 and intact.damaged_timestamps == 0
    cut = decode(w.finish()[:-1])           # no CRC: wild times are damage, not the firmware's
    s = cut.named("estDistance")
    assert cut.damaged_timestamps == 2 and s is not None
    assert s.t_us == [1_000_000, 1_010_000, 1_030_000, 1_040_000, 1_060_000]
    assert [v[0] for v in s.values] == [0, 1, 3, 4, 6]


def test_an_unknown_type_id_stops_decoding_where_the_reference_raises() -> None:
    w = LogWriter([EST_DISTANCE])
    w.event(EST_DISTANCE, 100, 1, 1.0)
    w.data += struct.pack("<HQ", 99, 200) + b"\0" * 5        # id 99: not in the header (KeyError there)
    stop = len(w.data) - 15
    w.event(EST_DISTANCE, 300, 2, 2.0)
    log = decode(w.finish())
    assert log.crc_ok and log.events_read == 1 and log.stopped_at == stop
    assert log.stop_reason == "unknown event type id 99"


def test_a_type_id_declared_twice_uses_the_layout_the_firmware_writes() -> None:
    """config.txt may name an event twice; the firmware declares both and writes with the first.
    The reference would decode those events with the second layout (2 bytes longer) and fail."""
    second = EventConfig(6, "estDistance", EST_DISTANCE.payload, (("range.zrange", "H"),))
    w = LogWriter([EST_DISTANCE, second])
    for k in range(3):
        w.event(EST_DISTANCE, 100 + k, k, 1.5)
    log = decode(w.finish())
    s = log.named("estDistance")
    assert log.complete and s is not None and s.values == [(0, 1.5), (1, 1.5), (2, 1.5)]
    assert len(log.types) == 2
    ff_first = EventConfig(0xFFFF, "fixedFrequency", (), (("a.b", "f"),))
    w = LogWriter([ff_first, FIXED_FREQUENCY])           # fixedFrequency: the last section counts
    w.event(FIXED_FREQUENCY, 5, 1.0, 2.0, 3.0)
    s = decode(w.finish()).named("fixedFrequency")
    assert s is not None and s.values == [(1.0, 2.0, 3.0)]


@pytest.mark.parametrize("data, needle", [
    (b"", "empty file"),                                            # reference: IndexError
    (b"\x00\x02\x00\x00\x00", "first byte 0x00"),                   # reference: "Unsupported format!"
    (b"\xbc\x03\x00\x00\x00", "format version 3"),                  # reference: "Unsupported version!"
    (b"\xbc\x02", "header is cut"),                                  # reference: struct.error
    (b"\xbc\x02\x00\x01\x00\x06\x00estDist", "header is cut"),       # reference: IndexError
])
def test_unreadable_logs_say_why(data: bytes, needle: str) -> None:
    with pytest.raises(UsdLogError, match=needle):
        decode(data)


def test_a_variable_of_unknown_size_stops_at_its_first_event() -> None:
    odd = EventConfig(8, "oddEvent", (("text", "s"),))
    w = LogWriter([EST_DISTANCE, odd])
    w.event(EST_DISTANCE, 1, 1, 1.0)
    w.data += struct.pack("<HQ", 8, 2) + b"x"
    log = decode(w.finish())
    assert log.events_read == 1 and log.stop_reason is not None and "'text(s)'" in log.stop_reason
    assert log.types[1].problem is not None


def _mutations(data: bytes) -> st.SearchStrategy[bytes]:
    def apply(ops: list[tuple[int, int, int, bytes]]) -> bytes:
        b = bytearray(data)
        for kind, pos, n, blob in ops:
            pos %= len(b) + 1
            if kind == 0 and pos < len(b):
                b[pos] ^= 1 << (n % 8)
            elif kind == 1:
                del b[pos:pos + n]
            elif kind == 2:
                b[pos:pos] = blob
            else:
                del b[pos:]
        return bytes(b)
    op = st.tuples(st.integers(0, 3), st.integers(0, 10_000), st.integers(0, 40), st.binary(max_size=24))
    return st.lists(op, min_size=1, max_size=6).map(apply)


_SMALL = small_log()[0]


@settings(max_examples=400, deadline=None)
@given(st.one_of(st.binary(max_size=400),
                 st.binary(max_size=300).map(lambda b: b"\xbc\x02\x00" + b),
                 _mutations(_SMALL)))
def test_fuzzed_logs_never_raise_anything_else(data: bytes) -> None:
    from pathlib import Path

    try:
        log = decode(data)
    except UsdLogError as e:
        assert str(e) and "\n" not in str(e)
        return
    assert log.header_bytes <= log.stopped_at <= log.size
    assert log.events_read == sum(len(s) for s in log.series.values())
    outputs = tables(log)
    for t in outputs:
        assert (t.skipped is None) == bool(t.rows)
    if log.events_read:
        text = report(Path("log00"), log, outputs, Path("/nonexistent-out"))
        assert "Traceback" not in text
