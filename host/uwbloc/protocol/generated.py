# Generated from protocol/uwbloc.yaml by protocol/generate.py — do not edit.
"""uwbloc wire protocol version 6: constants, enums and one frozen dataclass per
message, with encode()/decode() over compiled construct Structs. Every bad input raises
ProtocolError, whose .code matches the C decoders' return value for the same bytes."""
from __future__ import annotations

import struct as _struct
from dataclasses import dataclass
from enum import IntEnum, IntFlag
from typing import Any, ClassVar, Sequence, Union

from construct import (
    Array,
    ConstructError,
    Float32l,
    Int16sl,
    Int16ul,
    Int32sl,
    Int32ul,
    Int64ul,
    Int8ul,
    Struct,
)

PROTO_VERSION = 6
SPEC_HASH = 0x50305b7d

TICK_HZ = 63897600000  # DW1000 time base, 128 x 499.2 MHz (one tick = 15.650040 ps)
TIMESTAMP_BITS = 40  # DW1000 timestamps wrap every 2^40 ticks (17.2074 s)
SPEED_OF_LIGHT_MPS = 299702547  # radio propagation speed in air, Decawave's value
MAX_ANCHORS = 16  # anchors one tag ranges, or one calibration run handles (ids are 0-255, not indices)
DISTANCES_PER_PAGE = 6  # anchor entries in one app_distances reply
STATS_PER_PAGE = 2  # anchor entries in one app_stats reply
AGE_SATURATION_MS = 255  # distance_entry.age_ms saturates here (255 means this long or longer)
PAN_ID = 0xDECA  # default 802.15.4 PAN id of an uwbloc network
ADDR_ANCHOR_BASE = 0x100  # anchor n (0-255, as the Crazyflie numbers them) is ADDR_ANCHOR_BASE + n
ADDR_TAG_BASE = 0x200  # tag n is ADDR_TAG_BASE + n, n = the last byte of its Crazyradio address (0-255)
ADDR_BASE_STATION = 0x300  # short address of the base station
ADDR_BROADCAST = 0xFFFF  # 802.15.4 broadcast short address
FRAME_CONTROL_DATA = 0x8841  # 802.15.4 data frame, PAN id compression, 16-bit dst and src
TDOA_REMOTES = 8  # other anchors' latest packets one TDoA anchor packet reports
TDOA_PER_PAGE = 4  # TDoA pairs in one app_tdoa reply
TDOA_PAIRS = 16  # TDoA pairs the tag's table holds
MAX_SLOTS = 16  # time slots one TWR room can have (slot_count 0 = no slots: free ranging)
SLOT_AUTO = 0xFF  # app_config_set.slot: the slot is the last byte of the Crazyradio address modulo slot_count
PHASE_UNKNOWN = 0xFFFFFFFF  # a phase_us of a node that holds no slot schedule

# Engine parameters: the one table of timeouts, gaps and tries shared by the firmware images,
# the simulator and replay (PROTO_PARAM_* in C; not part of SPEC_HASH).
PARAM_TAG_REPLY_TIMEOUT_US = 2000  # the tag waits this long for ANSWER, and again for REPORT (an anchor replies from its main loop)
PARAM_TAG_RANGING_GAP_US = 500  # idle time between two of the tag's rangings
PARAM_TAG_STALE_US = 500000  # a distance-table entry without a good ranging for this long is flagged STALE
PARAM_TAG_DEFAULT_ANCHORS = 6  # anchors 0 .. n-1 the deck ranges until the host configures it
PARAM_ANCHOR_FINAL_TIMEOUT_US = 5000  # an anchor waits this long for the FINAL after its ANSWER (a PING of any tag preempts the wait)
PARAM_LOCALIZE_REPLY_TIMEOUT_US = 2000  # self-localization: the initiating anchor waits this long for ANSWER and for REPORT
PARAM_LOCALIZE_RANGING_GAP_US = 0  # self-localization: idle time between two rangings (0: back to back)
PARAM_LOCALIZE_ACK_TIMEOUT_US = 2000  # wait for LOCALIZE_ACK before sending the token again
PARAM_LOCALIZE_TOKEN_TRIES = 5  # LOCALIZE transmissions before an anchor is skipped
PARAM_LOCALIZE_ATTEMPTS_PER_RANGING = 3  # a pair ends after rangings x this many attempts at most
PARAM_LOCALIZE_TX_TIMEOUT_US = 5000  # a transmission whose PACKET_SENT never comes is taken as sent after this long
PARAM_LOCALIZE_MCU_MARGIN_US = 500  # slack for the token sender's microcontroller between its ACK timeout and its next transmission
PARAM_BASE_SILENCE_MARGIN_US = 500000  # added to the longest healthy silence before the base station gives a session up
PARAM_RADIO_RETRY_US = 1000  # an engine whose radio refused to listen tries again after this long
PARAM_TDMA_SLOT_US = 8600  # length of one time slot: six DS-TWR exchanges (a round of six anchors) at 6.8 Mbps with a 128-symbol preamble
PARAM_TDMA_GUARD_US = 300  # a tag's first PING RMARKER comes no earlier than this after its slot starts (preamble, sync error)
PARAM_TDMA_EXCHANGE_US = 1300  # budget of one exchange from the PING's RMARKER to the end of the REPORT: none starts later in its slot
PARAM_TDMA_REPLY_TIMEOUT_US = 600  # in its slot the tag waits at most this long for ANSWER and for REPORT (a lost frame must not eat the slot)
PARAM_TDMA_FINAL_CUTOFF_US = 700  # a tag sends no FINAL later than this before its slot ends (it gives the exchange up)
PARAM_TDMA_TOLERANCE_US = 150  # an anchor accepts a PING this far outside its slot's window (the tags' sync error)
PARAM_TDMA_ANCHOR_GAIN_SHIFT = 3  # an anchor moves its schedule by 1/2^this of a tag's disagreement per accepted PING
PARAM_TDMA_ANCHOR_DISPUTES = 3  # an anchor takes the tags' word over its schedule after this many PINGs in a row it refused that their senders placed in their slots
PARAM_TDMA_ANCHOR_HOLD_US = 1000000  # an anchor forgets its schedule after this long without an accepted slotted PING
PARAM_TDMA_TAG_HOLD_US = 500000  # a tag whose last ANSWER is older than this listens for the schedule again
PARAM_TDMA_TAG_LOST_RANGINGS = 12  # a tag listens for the schedule again after this many slotted rangings in a row without an ANSWER
PARAM_TDMA_DEFAULT_SLOTS = 0  # slot count of the deck until the host sets one (0: none; the deck listens at power-on and joins a room that runs slots)
PARAMETERS: dict[str, int] = {
    'TAG_REPLY_TIMEOUT_US': PARAM_TAG_REPLY_TIMEOUT_US,
    'TAG_RANGING_GAP_US': PARAM_TAG_RANGING_GAP_US,
    'TAG_STALE_US': PARAM_TAG_STALE_US,
    'TAG_DEFAULT_ANCHORS': PARAM_TAG_DEFAULT_ANCHORS,
    'ANCHOR_FINAL_TIMEOUT_US': PARAM_ANCHOR_FINAL_TIMEOUT_US,
    'LOCALIZE_REPLY_TIMEOUT_US': PARAM_LOCALIZE_REPLY_TIMEOUT_US,
    'LOCALIZE_RANGING_GAP_US': PARAM_LOCALIZE_RANGING_GAP_US,
    'LOCALIZE_ACK_TIMEOUT_US': PARAM_LOCALIZE_ACK_TIMEOUT_US,
    'LOCALIZE_TOKEN_TRIES': PARAM_LOCALIZE_TOKEN_TRIES,
    'LOCALIZE_ATTEMPTS_PER_RANGING': PARAM_LOCALIZE_ATTEMPTS_PER_RANGING,
    'LOCALIZE_TX_TIMEOUT_US': PARAM_LOCALIZE_TX_TIMEOUT_US,
    'LOCALIZE_MCU_MARGIN_US': PARAM_LOCALIZE_MCU_MARGIN_US,
    'BASE_SILENCE_MARGIN_US': PARAM_BASE_SILENCE_MARGIN_US,
    'RADIO_RETRY_US': PARAM_RADIO_RETRY_US,
    'TDMA_SLOT_US': PARAM_TDMA_SLOT_US,
    'TDMA_GUARD_US': PARAM_TDMA_GUARD_US,
    'TDMA_EXCHANGE_US': PARAM_TDMA_EXCHANGE_US,
    'TDMA_REPLY_TIMEOUT_US': PARAM_TDMA_REPLY_TIMEOUT_US,
    'TDMA_FINAL_CUTOFF_US': PARAM_TDMA_FINAL_CUTOFF_US,
    'TDMA_TOLERANCE_US': PARAM_TDMA_TOLERANCE_US,
    'TDMA_ANCHOR_GAIN_SHIFT': PARAM_TDMA_ANCHOR_GAIN_SHIFT,
    'TDMA_ANCHOR_DISPUTES': PARAM_TDMA_ANCHOR_DISPUTES,
    'TDMA_ANCHOR_HOLD_US': PARAM_TDMA_ANCHOR_HOLD_US,
    'TDMA_TAG_HOLD_US': PARAM_TDMA_TAG_HOLD_US,
    'TDMA_TAG_LOST_RANGINGS': PARAM_TDMA_TAG_LOST_RANGINGS,
    'TDMA_DEFAULT_SLOTS': PARAM_TDMA_DEFAULT_SLOTS,
}


class ErrorCode(IntEnum):
    """Error codes shared with the C core (negative return values)."""

    OK = 0  # success
    SHORT = -1  # input shorter than the message
    LONG = -2  # input longer than the message
    TYPE = -3  # type byte names another message
    RANGE = -4  # a field value is out of its range, not an enum member, or not its constant
    NOSPACE = -5  # output buffer too small
    CRC = -6  # checksum mismatch
    FRAMING = -7  # malformed COBS frame
    ARG = -8  # invalid argument
    STATE = -9  # operation not allowed in the current state
    RADIO = -10  # the radio refused or failed an operation
    TIMEOUT = -11  # no answer in time
    OVERFLOW = -12  # an interval is too long for exact 64-bit TWR arithmetic
    HW = -13  # hardware did not respond as expected (e.g. wrong device id)

class ProtocolError(ValueError):
    """Bad bytes or bad field values; the only exception encode/decode raise for bad input.
    `code` is the ErrorCode a C decoder returns for the same input."""

    def __init__(self, code: ErrorCode, message: str) -> None:
        super().__init__(f"{message} [{code.name}]")
        self.code = code


def _as_bytes(data: object, what: str) -> bytes:
    if isinstance(data, bytes):
        return data
    if isinstance(data, (bytearray, memoryview)):
        return bytes(data)
    raise ProtocolError(ErrorCode.ARG, f"{what}: expected bytes, got {type(data).__name__}")


def _frame(data: object, cls: Any) -> bytes:
    """Length and type checks, in the C decoders' order: SHORT, TYPE, SHORT/LONG."""
    if type(data) is not bytes:
        data = _as_bytes(data, cls.__name__)
    n = len(data)
    t = cls.TYPE_OFFSET
    if n <= t:
        raise ProtocolError(ErrorCode.SHORT, f"{cls.__name__}: {n} bytes, needs {cls.SIZE}")
    if data[t] != cls.ID:
        raise ProtocolError(ErrorCode.TYPE, f"{cls.__name__}: type byte 0x{data[t]:02x}, expected 0x{cls.ID:02x}")
    if n != cls.SIZE:
        code = ErrorCode.SHORT if n < cls.SIZE else ErrorCode.LONG
        raise ProtocolError(code, f"{cls.__name__}: {n} bytes, needs {cls.SIZE}")
    return data


def _range_error(what: str, value: object, rule: str) -> ProtocolError:
    return ProtocolError(ErrorCode.RANGE, f"{what} = {value!r}: {rule}")


# Encoding: accept what the field can hold, refuse everything else with ProtocolError.

def _int(v: object, lo: int, hi: int, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):  # bool is an int, but never a field value
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected int, got {type(v).__name__}")
    n = int(v)  # IntEnum/IntFlag members become plain ints
    if not lo <= n <= hi:
        raise _range_error(what, n, f"outside {lo}..{hi}")
    return n


def _enum(v: object, members: frozenset[int], enum: str, what: str) -> int:
    n = _int(v, -(1 << 63), (1 << 64) - 1, what)
    if n not in members:
        raise _range_error(what, n, f"not a member of {enum}")
    return n


def _flags(v: object, mask: int, flags: str, what: str) -> int:
    n = _int(v, 0, (1 << 64) - 1, what)
    if n & ~mask:
        raise _range_error(what, n, f"bits outside {flags} (0x{mask:x})")
    return n


def _float(v: object, lo: float | None, hi: float | None, packer: _struct.Struct, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected float, got {type(v).__name__}")
    try:
        x = float(v)
        packer.pack(x)  # refuses finite values the format cannot hold
    except (OverflowError, _struct.error):
        raise _range_error(what, v, "does not fit the float format") from None
    # Written so that NaN fails a declared bound, as in C.
    if (lo is not None and not x >= lo) or (hi is not None and not x <= hi):
        raise _range_error(what, v, f"outside {lo}..{hi}")
    return x


def _seq(v: Any, n: int, what: str) -> Sequence[Any]:
    if not isinstance(v, (tuple, list)):
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected a tuple of {n}, got {type(v).__name__}")
    if len(v) != n:
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected {n} items, got {len(v)}")
    return v


def _obj(v: Any, cls: Any, what: str) -> Any:
    if not isinstance(v, cls):
        raise ProtocolError(ErrorCode.ARG, f"{what}: expected {cls.__name__}, got {type(v).__name__}")
    return v


def _build(cs: Any, obj: dict[str, Any], what: str) -> bytes:
    try:
        return bytes(cs.build(obj))
    except (ConstructError, _struct.error, OverflowError, TypeError, ValueError) as exc:
        raise ProtocolError(ErrorCode.RANGE, f"{what}: {exc}") from None


def _parse(cs: Any, data: bytes, what: str) -> Any:
    try:
        return cs.parse(data)
    except ConstructError as exc:  # unreachable after _frame(); kept so nothing else escapes
        raise ProtocolError(ErrorCode.SHORT, f"{what}: {exc}") from None


# Decoding: construct has produced ints/floats of the right width; check the spec's rules.

def _dec_range(v: Any, lo: Any, hi: Any, what: str) -> Any:
    if not (v >= lo and v <= hi):  # NaN fails
        raise _range_error(what, v, f"outside {lo}..{hi}")
    return v


def _dec_min(v: Any, lo: Any, what: str) -> Any:
    if not v >= lo:
        raise _range_error(what, v, f"below {lo}")
    return v


def _dec_max(v: Any, hi: Any, what: str) -> Any:
    if not v <= hi:
        raise _range_error(what, v, f"above {hi}")
    return v


def _dec_enum(v: int, by_value: dict[int, Any], enum: str, what: str) -> Any:
    e = by_value.get(v)
    if e is None:
        raise _range_error(what, v, f"not a member of {enum}")
    return e


def _dec_flags(v: int, cls: Any, mask: int, cache: dict[int, Any], what: str) -> Any:
    f = cache.get(v)
    if f is None:
        if v & ~mask:
            raise _range_error(what, v, f"bits outside {cls.__name__} (0x{mask:x})")
        f = cache[v] = cls(v)
    return f


def _dec_const(v: int, const: int, what: str) -> None:
    if v != const:
        raise _range_error(what, v, f"must be 0x{const:x}")


class UwbType(IntEnum):
    """payload type of an UWB frame; a reply has type = request type + 1 (seed 2.1.1)"""

    PING = 1
    ANSWER = 2
    FINAL = 3
    REPORT = 4
    LOCALIZE = 16
    LOCALIZE_ACK = 17
    ANCHOR_RANGE = 18
    LOCALIZE_DONE = 19
    TDOA = 32


_UWB_TYPE_VALUES = frozenset(int(v) for v in UwbType)
_UWB_TYPE_BY_VALUE = {int(v): v for v in UwbType}


class AppType(IntEnum):
    """first byte of a Crazyradio app-channel packet"""

    POLL = 0x01
    CONFIG_SET = 0x02
    DISTANCES = 0x81
    ATTITUDE = 0x82
    STATS = 0x83
    CONFIG = 0x84
    TDOA = 0x85
    ERROR = 0xEE


_APP_TYPE_VALUES = frozenset(int(v) for v in AppType)
_APP_TYPE_BY_VALUE = {int(v): v for v in AppType}


class PollKind(IntEnum):
    """what a poll request asks for"""

    DISTANCES = 1
    ATTITUDE = 2
    STATS = 3
    CONFIG = 4
    TDOA = 5


_POLL_KIND_VALUES = frozenset(int(v) for v in PollKind)
_POLL_KIND_BY_VALUE = {int(v): v for v in PollKind}


class TagMode(IntEnum):
    """what the Crazyflie's radio does: two-way ranging with the anchors, or listening to TDoA anchors (docs/tdoa.md)"""

    TWR = 0
    TDOA = 1


_TAG_MODE_VALUES = frozenset(int(v) for v in TagMode)
_TAG_MODE_BY_VALUE = {int(v): v for v in TagMode}


class SerialType(IntEnum):
    """first byte of a base-station serial frame (inside COBS, before the CRC)"""

    START_LOCALIZE = 0x01
    STATUS_REQUEST = 0x02
    ANCHOR_RANGE = 0x81
    LOCALIZE_DONE = 0x82
    STATUS = 0x83
    ERROR = 0xEE


_SERIAL_TYPE_VALUES = frozenset(int(v) for v in SerialType)
_SERIAL_TYPE_BY_VALUE = {int(v): v for v in SerialType}


class BaseState(IntEnum):
    """state of the base station"""

    IDLE = 0
    LOCALIZING = 1
    FAULT = 2


_BASE_STATE_VALUES = frozenset(int(v) for v in BaseState)
_BASE_STATE_BY_VALUE = {int(v): v for v in BaseState}


class LocalizeEnd(IntEnum):
    """what a serial_localize_done reports"""

    TURN = 0
    COMPLETE = 1
    GAVE_UP = 2


_LOCALIZE_END_VALUES = frozenset(int(v) for v in LocalizeEnd)
_LOCALIZE_END_BY_VALUE = {int(v): v for v in LocalizeEnd}


class DistFlag(IntFlag):
    """status of one anchor's entry in the onboard distance table"""

    VALID = 0x01  # the entry holds a distance (some ranging has succeeded)
    FRESH = 0x02  # a ranging succeeded that no reply the host acknowledged (app_poll.seen_seq) carried yet
    REPLACED = 0x04  # the latest ranging failed; the value is the last valid one (seed 5.3.2)
    CORRECTED = 0x08  # the latest value was limited by the eq. 5.2 threshold correction
    STALE = 0x10  # no successful ranging within the table's stale time


DIST_FLAG_ALL = 0x1f
_DIST_FLAG_CACHE: dict[int, DistFlag] = {}


class TdoaFlag(IntFlag):
    """state of a TDoA anchor, in each of its packets"""

    TX_TIME = 0x01  # tx_time is this packet's transmit time (clear in an anchor's first packets)
    SYNCED = 0x02  # the anchor took its slot from another anchor's packet in the last cycle


TDOA_FLAG_ALL = 0x03
_TDOA_FLAG_CACHE: dict[int, TdoaFlag] = {}


@dataclass(frozen=True)
class LinkInfo:
    name: str
    max_size: int
    header_size: int
    type_offset: int
    largest_size: int
    trailer_size: int
    trailer_crc: str | None


LINKS: dict[str, LinkInfo] = {
    'uwb': LinkInfo('uwb', 125, 9, 9, 89, 2, 'kermit'),
    'app': LinkInfo('app', 30, 0, 0, 30, 0, None),
    'serial': LinkInfo('serial', 64, 0, 0, 24, 2, 'crc-ccitt-false'),
}

_PACK_F32 = _struct.Struct('<f')
_PACK_F64 = _struct.Struct('<d')


_CS_MAC_HEADER = Struct(
    'frame_control' / Int16ul,
    'seq' / Int8ul,
    'pan_id' / Int16ul,
    'dst' / Int16ul,
    'src' / Int16ul,
)


@dataclass(frozen=True, slots=True)
class MacHeader:
    """802.15.4 MAC header with 16-bit addresses and PAN id compression (9 bytes)."""

    seq: int = 0  # ranging sequence number; replies echo it
    pan_id: int = 0
    dst: int = 0
    src: int = 0

    SIZE: ClassVar[int] = 9
    NAME: ClassVar[str] = 'mac_header'

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'frame_control': 34881,
            'seq': _int(self.seq, 0, 255, where + '.seq'),
            'pan_id': _int(self.pan_id, 0, 65535, where + '.pan_id'),
            'dst': _int(self.dst, 0, 65535, where + '.dst'),
            'src': _int(self.src, 0, 65535, where + '.src'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> MacHeader:
        _dec_const(c['frame_control'], 0x8841, 'MacHeader.frame_control')
        return cls(c['seq'], c['pan_id'], c['dst'], c['src'])


_CS_DISTANCE_ENTRY = Struct(
    'distance_mm' / Int16ul,
    'flags' / Int8ul,
    'age_ms' / Int8ul,
)


@dataclass(frozen=True, slots=True)
class DistanceEntry:
    """distance_entry (4 bytes)."""

    distance_mm: int = 0  # 0 = no value yet; saturates at 65535
    flags: DistFlag = DistFlag(0)
    age_ms: int = 0  # time since this anchor's last successful ranging, saturating

    SIZE: ClassVar[int] = 4
    NAME: ClassVar[str] = 'distance_entry'

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'distance_mm': _int(self.distance_mm, 0, 65535, where + '.distance_mm'),
            'flags': _flags(self.flags, 0x1f, 'DistFlag', where + '.flags'),
            'age_ms': _int(self.age_ms, 0, 255, where + '.age_ms'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> DistanceEntry:
        return cls(
            c['distance_mm'],
            _dec_flags(c['flags'], DistFlag, 0x1f, _DIST_FLAG_CACHE, 'DistanceEntry.flags'),
            c['age_ms'],
        )


_CS_TDOA_REMOTE = Struct(
    'anchor' / Int8ul,
    'seq' / Int8ul,
    'rx_time' / Int32ul,
    'distance_mm' / Int16ul,
)


@dataclass(frozen=True, slots=True)
class TdoaRemote:
    """what a TDoA anchor heard of another anchor's latest packet (8 bytes)."""

    anchor: int = 0  # the other anchor's id
    seq: int = 0  # sequence number of its latest packet heard
    rx_time: int = 0  # receive time of that packet, low 32 bits of this anchor's clock
    distance_mm: int = 0  # this anchor's filtered distance to it (0 = not measured yet)

    SIZE: ClassVar[int] = 8
    NAME: ClassVar[str] = 'tdoa_remote'

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'anchor': _int(self.anchor, 0, 255, where + '.anchor'),
            'seq': _int(self.seq, 0, 255, where + '.seq'),
            'rx_time': _int(self.rx_time, 0, 4294967295, where + '.rx_time'),
            'distance_mm': _int(self.distance_mm, 0, 65535, where + '.distance_mm'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> TdoaRemote:
        return cls(c['anchor'], c['seq'], c['rx_time'], c['distance_mm'])


_CS_TDOA_ENTRY = Struct(
    'anchor_a' / Int8ul,
    'anchor_b' / Int8ul,
    'tdoa_mm' / Int16sl,
    'count' / Int8ul,
    'age_ms' / Int8ul,
)


@dataclass(frozen=True, slots=True)
class TdoaEntry:
    """tdoa_entry (6 bytes)."""

    anchor_a: int = 0
    anchor_b: int = 0
    tdoa_mm: int = 0  # mean of distance to anchor_b minus distance to anchor_a, saturating
    count: int = 0  # TDoA measurements in the mean (new since the previous latch), saturating
    age_ms: int = 0  # age of the mean's measurement time when this page was sent, saturating

    SIZE: ClassVar[int] = 6
    NAME: ClassVar[str] = 'tdoa_entry'

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'anchor_a': _int(self.anchor_a, 0, 255, where + '.anchor_a'),
            'anchor_b': _int(self.anchor_b, 0, 255, where + '.anchor_b'),
            'tdoa_mm': _int(self.tdoa_mm, -32768, 32767, where + '.tdoa_mm'),
            'count': _int(self.count, 0, 255, where + '.count'),
            'age_ms': _int(self.age_ms, 0, 255, where + '.age_ms'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> TdoaEntry:
        return cls(c['anchor_a'], c['anchor_b'], c['tdoa_mm'], c['count'], c['age_ms'])


_CS_STATS_ENTRY = Struct(
    'anchor_id' / Int8ul,
    'rangings' / Int32ul,
    'failures' / Int32ul,
    'corrections' / Int32ul,
)


@dataclass(frozen=True, slots=True)
class StatsEntry:
    """stats_entry (13 bytes)."""

    anchor_id: int = 0  # entries past anchor_total are unused (all zero)
    rangings: int = 0  # ranging attempts
    failures: int = 0  # failed rangings (bad readings, replaced by the last value)
    corrections: int = 0  # readings limited by the eq. 5.2 correction

    SIZE: ClassVar[int] = 13
    NAME: ClassVar[str] = 'stats_entry'

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'anchor_id': _int(self.anchor_id, 0, 255, where + '.anchor_id'),
            'rangings': _int(self.rangings, 0, 4294967295, where + '.rangings'),
            'failures': _int(self.failures, 0, 4294967295, where + '.failures'),
            'corrections': _int(self.corrections, 0, 4294967295, where + '.corrections'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> StatsEntry:
        return cls(c['anchor_id'], c['rangings'], c['failures'], c['corrections'])


_CS_UWB_PING = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'slot' / Int8ul,
    'slot_count' / Int8ul,
    'phase_us' / Int32ul,
).compile()


@dataclass(frozen=True, slots=True)
class UwbPing:
    """tag -> anchor: starts a ranging (tag stamps T1, anchor T2) (16 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    slot: int = 0  # the tag's time slot (below slot_count; 0 without slots)
    slot_count: int = 0  # slots of the tag's superframe; 0: no slots (an anchor holding a schedule ignores the PING)
    phase_us: int = 0  # where the tag believes this PING's RMARKER falls in the superframe; PHASE_UNKNOWN while it has no schedule

    ID: ClassVar[int] = 0x01  # UwbType.PING
    SIZE: ClassVar[int] = 16
    FINGERPRINT: ClassVar[int] = 0x95e63134
    CRC_EXTRA: ClassVar[int] = 0x76
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_ping'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'slot': 10, 'slot_count': 11, 'phase_us': 12}

    def encode(self) -> bytes:
        return _build(_CS_UWB_PING, self._to_c('UwbPing'), 'UwbPing')

    @classmethod
    def decode(cls, data: bytes) -> UwbPing:
        return cls._from_c(_parse(_CS_UWB_PING, _frame(data, cls), 'UwbPing'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 1,
            'slot': _int(self.slot, 0, 255, where + '.slot'),
            'slot_count': _int(self.slot_count, 0, 16, where + '.slot_count'),
            'phase_us': _int(self.phase_us, 0, 4294967295, where + '.phase_us'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbPing:
        return cls(
            MacHeader._from_c(c['hdr']),
            c['slot'],
            _dec_max(c['slot_count'], 16, 'UwbPing.slot_count'),
            c['phase_us'],
        )


_CS_UWB_ANSWER = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'slot_count' / Int8ul,
    'phase_us' / Int32ul,
).compile()


@dataclass(frozen=True, slots=True)
class UwbAnswer:
    """anchor -> tag (anchor stamps T3, tag T4) (15 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    slot_count: int = 0  # slots of the anchor's schedule; 0: the PING had no slots
    phase_us: int = 0  # where the PING's RMARKER fell in the anchor's superframe; PHASE_UNKNOWN without slots

    ID: ClassVar[int] = 0x02  # UwbType.ANSWER
    SIZE: ClassVar[int] = 15
    FINGERPRINT: ClassVar[int] = 0x049e4950
    CRC_EXTRA: ClassVar[int] = 0x83
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_answer'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'slot_count': 10, 'phase_us': 11}

    def encode(self) -> bytes:
        return _build(_CS_UWB_ANSWER, self._to_c('UwbAnswer'), 'UwbAnswer')

    @classmethod
    def decode(cls, data: bytes) -> UwbAnswer:
        return cls._from_c(_parse(_CS_UWB_ANSWER, _frame(data, cls), 'UwbAnswer'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 2,
            'slot_count': _int(self.slot_count, 0, 16, where + '.slot_count'),
            'phase_us': _int(self.phase_us, 0, 4294967295, where + '.phase_us'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbAnswer:
        return cls(
            MacHeader._from_c(c['hdr']),
            _dec_max(c['slot_count'], 16, 'UwbAnswer.slot_count'),
            c['phase_us'],
        )


_CS_UWB_FINAL = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class UwbFinal:
    """tag -> anchor (tag stamps T5, anchor T6) (10 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression

    ID: ClassVar[int] = 0x03  # UwbType.FINAL
    SIZE: ClassVar[int] = 10
    FINGERPRINT: ClassVar[int] = 0x55b401f1
    CRC_EXTRA: ClassVar[int] = 0x11
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_final'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {}

    def encode(self) -> bytes:
        return _build(_CS_UWB_FINAL, self._to_c('UwbFinal'), 'UwbFinal')

    @classmethod
    def decode(cls, data: bytes) -> UwbFinal:
        return cls._from_c(_parse(_CS_UWB_FINAL, _frame(data, cls), 'UwbFinal'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 3,
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbFinal:
        return cls(MacHeader._from_c(c['hdr']))


_CS_UWB_REPORT = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'treply1' / Int64ul,
    'tround2' / Int64ul,
).compile()


@dataclass(frozen=True, slots=True)
class UwbReport:
    """anchor -> tag: the anchor's two intervals (seed fig. 2.1b) (26 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    treply1: int = 0  # T3 - T2 in ticks (mod 2^40)
    tround2: int = 0  # T6 - T3 in ticks (mod 2^40)

    ID: ClassVar[int] = 0x04  # UwbType.REPORT
    SIZE: ClassVar[int] = 26
    FINGERPRINT: ClassVar[int] = 0x1e960c26
    CRC_EXTRA: ClassVar[int] = 0xa2
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_report'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'treply1': 10, 'tround2': 18}

    def encode(self) -> bytes:
        return _build(_CS_UWB_REPORT, self._to_c('UwbReport'), 'UwbReport')

    @classmethod
    def decode(cls, data: bytes) -> UwbReport:
        return cls._from_c(_parse(_CS_UWB_REPORT, _frame(data, cls), 'UwbReport'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 4,
            'treply1': _int(self.treply1, 0, 18446744073709551615, where + '.treply1'),
            'tround2': _int(self.tround2, 0, 18446744073709551615, where + '.tround2'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbReport:
        return cls(MacHeader._from_c(c['hdr']), c['treply1'], c['tround2'])


_CS_UWB_LOCALIZE = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'session' / Int8ul,
    'rangings' / Int8ul,
    'anchor_count' / Int8ul,
    'anchor_ids' / Array(16, Int8ul),
    'done_mask' / Int16ul,
    'skipped_mask' / Int16ul,
    'base_addr' / Int16ul,
    'pair_timeout_ms' / Int16ul,
).compile()


@dataclass(frozen=True, slots=True)
class UwbLocalize:
    """token: the receiving anchor ranges every other anchor of the list, then passes the token on (37 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    session: int = 0
    rangings: int = 1  # rangings per anchor pair
    anchor_count: int = 1
    anchor_ids: tuple[int, ...] = (0,) * 16  # the anchors taking part, strictly ascending; the first anchor_count are used
    done_mask: int = 0  # bit i: anchor_ids[i] already held the token
    skipped_mask: int = 0  # bit i: anchor_ids[i] did not take the token (no LOCALIZE_ACK after the retries)
    base_addr: int = 0  # where distance reports go, and where the token returns at the end
    pair_timeout_ms: int = 1  # give up on a pair after this long without a good ranging (the host's setting)

    ID: ClassVar[int] = 0x10  # UwbType.LOCALIZE
    SIZE: ClassVar[int] = 37
    FINGERPRINT: ClassVar[int] = 0xe7d560b9
    CRC_EXTRA: ClassVar[int] = 0xeb
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_localize'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'session': 10, 'rangings': 11, 'anchor_count': 12, 'anchor_ids': 13, 'done_mask': 29, 'skipped_mask': 31, 'base_addr': 33, 'pair_timeout_ms': 35}

    def encode(self) -> bytes:
        return _build(_CS_UWB_LOCALIZE, self._to_c('UwbLocalize'), 'UwbLocalize')

    @classmethod
    def decode(cls, data: bytes) -> UwbLocalize:
        return cls._from_c(_parse(_CS_UWB_LOCALIZE, _frame(data, cls), 'UwbLocalize'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 16,
            'session': _int(self.session, 0, 255, where + '.session'),
            'rangings': _int(self.rangings, 1, 255, where + '.rangings'),
            'anchor_count': _int(self.anchor_count, 1, 16, where + '.anchor_count'),
            'anchor_ids': [_int(v, 0, 255, f"{where}.anchor_ids[{i}]")
                for i, v in enumerate(_seq(self.anchor_ids, 16, where + '.anchor_ids'))],
            'done_mask': _int(self.done_mask, 0, 65535, where + '.done_mask'),
            'skipped_mask': _int(self.skipped_mask, 0, 65535, where + '.skipped_mask'),
            'base_addr': _int(self.base_addr, 0, 65535, where + '.base_addr'),
            'pair_timeout_ms': _int(self.pair_timeout_ms, 1, 65535, where + '.pair_timeout_ms'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbLocalize:
        return cls(
            MacHeader._from_c(c['hdr']),
            c['session'],
            _dec_min(c['rangings'], 1, 'UwbLocalize.rangings'),
            _dec_range(c['anchor_count'], 1, 16, 'UwbLocalize.anchor_count'),
            tuple(c['anchor_ids']),
            c['done_mask'],
            c['skipped_mask'],
            c['base_addr'],
            _dec_min(c['pair_timeout_ms'], 1, 'UwbLocalize.pair_timeout_ms'),
        )


_CS_UWB_LOCALIZE_ACK = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'session' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class UwbLocalizeAck:
    """anchor -> sender of the token: token taken (11 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    session: int = 0

    ID: ClassVar[int] = 0x11  # UwbType.LOCALIZE_ACK
    SIZE: ClassVar[int] = 11
    FINGERPRINT: ClassVar[int] = 0xe96cc1f3
    CRC_EXTRA: ClassVar[int] = 0xb7
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_localize_ack'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'session': 10}

    def encode(self) -> bytes:
        return _build(_CS_UWB_LOCALIZE_ACK, self._to_c('UwbLocalizeAck'), 'UwbLocalizeAck')

    @classmethod
    def decode(cls, data: bytes) -> UwbLocalizeAck:
        return cls._from_c(_parse(_CS_UWB_LOCALIZE_ACK, _frame(data, cls), 'UwbLocalizeAck'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 17,
            'session': _int(self.session, 0, 255, where + '.session'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbLocalizeAck:
        return cls(MacHeader._from_c(c['hdr']), c['session'])


_CS_UWB_ANCHOR_RANGE = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'session' / Int8ul,
    'initiator' / Int8ul,
    'responder' / Int8ul,
    'index' / Int8ul,
    'distance_mm' / Int32sl,
).compile()


@dataclass(frozen=True, slots=True)
class UwbAnchorRange:
    """anchor -> base station: one anchor-to-anchor ranging (18 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    session: int = 0
    initiator: int = 0  # anchor id
    responder: int = 0  # anchor id
    index: int = 0  # ranging number within the pair
    distance_mm: int = 0  # 0 = failed ranging

    ID: ClassVar[int] = 0x12  # UwbType.ANCHOR_RANGE
    SIZE: ClassVar[int] = 18
    FINGERPRINT: ClassVar[int] = 0x473d39cb
    CRC_EXTRA: ClassVar[int] = 0x88
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_anchor_range'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'session': 10, 'initiator': 11, 'responder': 12, 'index': 13, 'distance_mm': 14}

    def encode(self) -> bytes:
        return _build(_CS_UWB_ANCHOR_RANGE, self._to_c('UwbAnchorRange'), 'UwbAnchorRange')

    @classmethod
    def decode(cls, data: bytes) -> UwbAnchorRange:
        return cls._from_c(_parse(_CS_UWB_ANCHOR_RANGE, _frame(data, cls), 'UwbAnchorRange'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 18,
            'session': _int(self.session, 0, 255, where + '.session'),
            'initiator': _int(self.initiator, 0, 255, where + '.initiator'),
            'responder': _int(self.responder, 0, 255, where + '.responder'),
            'index': _int(self.index, 0, 255, where + '.index'),
            'distance_mm': _int(self.distance_mm, -2147483648, 2147483647, where + '.distance_mm'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbAnchorRange:
        return cls(
            MacHeader._from_c(c['hdr']),
            c['session'],
            c['initiator'],
            c['responder'],
            c['index'],
            c['distance_mm'],
        )


_CS_UWB_LOCALIZE_DONE = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'session' / Int8ul,
    'anchor' / Int8ul,
    'answered_mask' / Int16ul,
    'missing_mask' / Int16ul,
).compile()


@dataclass(frozen=True, slots=True)
class UwbLocalizeDone:
    """anchor -> base station: this anchor finished its turn (16 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    session: int = 0
    anchor: int = 0  # anchor id
    answered_mask: int = 0  # bit i: the token's anchor_ids[i] answered at least one ranging
    missing_mask: int = 0  # bit i: the token's anchor_ids[i] never answered

    ID: ClassVar[int] = 0x13  # UwbType.LOCALIZE_DONE
    SIZE: ClassVar[int] = 16
    FINGERPRINT: ClassVar[int] = 0xe364012b
    CRC_EXTRA: ClassVar[int] = 0xad
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_localize_done'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'session': 10, 'anchor': 11, 'answered_mask': 12, 'missing_mask': 14}

    def encode(self) -> bytes:
        return _build(_CS_UWB_LOCALIZE_DONE, self._to_c('UwbLocalizeDone'), 'UwbLocalizeDone')

    @classmethod
    def decode(cls, data: bytes) -> UwbLocalizeDone:
        return cls._from_c(_parse(_CS_UWB_LOCALIZE_DONE, _frame(data, cls), 'UwbLocalizeDone'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 19,
            'session': _int(self.session, 0, 255, where + '.session'),
            'anchor': _int(self.anchor, 0, 255, where + '.anchor'),
            'answered_mask': _int(self.answered_mask, 0, 65535, where + '.answered_mask'),
            'missing_mask': _int(self.missing_mask, 0, 65535, where + '.missing_mask'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbLocalizeDone:
        return cls(
            MacHeader._from_c(c['hdr']),
            c['session'],
            c['anchor'],
            c['answered_mask'],
            c['missing_mask'],
        )


_CS_UWB_TDOA = Struct(
    'hdr' / _CS_MAC_HEADER,
    'type' / Int8ul,
    'anchor' / Int8ul,
    'flags' / Int8ul,
    'slot' / Int8ul,
    'slot_count' / Int8ul,
    'slot_us' / Int16ul,
    'tx_time' / Int64ul,
    'remote_count' / Int8ul,
    'remotes' / Array(8, _CS_TDOA_REMOTE),
).compile()


@dataclass(frozen=True, slots=True)
class UwbTdoa:
    """anchor -> everyone (dst broadcast, mac seq = this anchor's packet number): one TDoA slot (89 bytes on link uwb)."""

    hdr: MacHeader = MacHeader()  # 802.15.4 MAC header with 16-bit addresses and PAN id compression
    anchor: int = 0  # anchor id (0-255), independent of the 802.15.4 address
    flags: TdoaFlag = TdoaFlag(0)
    slot: int = 0  # this anchor's slot in the cycle
    slot_count: int = 1  # slots per cycle
    slot_us: int = 1  # slot length
    tx_time: int = 0  # transmit time (RMARKER) of this packet, 40-bit clock of the anchor
    remote_count: int = 0  # entries of remotes in use, most recently heard first
    remotes: tuple[TdoaRemote, ...] = (TdoaRemote(),) * 8

    ID: ClassVar[int] = 0x20  # UwbType.TDOA
    SIZE: ClassVar[int] = 89
    FINGERPRINT: ClassVar[int] = 0x345aa92c
    CRC_EXTRA: ClassVar[int] = 0xeb
    LINK: ClassVar[str] = 'uwb'
    NAME: ClassVar[str] = 'uwb_tdoa'
    TYPE_OFFSET: ClassVar[int] = 9
    OFFSETS: ClassVar[dict[str, int]] = {'anchor': 10, 'flags': 11, 'slot': 12, 'slot_count': 13, 'slot_us': 14, 'tx_time': 16, 'remote_count': 24, 'remotes': 25}

    def encode(self) -> bytes:
        return _build(_CS_UWB_TDOA, self._to_c('UwbTdoa'), 'UwbTdoa')

    @classmethod
    def decode(cls, data: bytes) -> UwbTdoa:
        return cls._from_c(_parse(_CS_UWB_TDOA, _frame(data, cls), 'UwbTdoa'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'hdr': _obj(self.hdr, MacHeader, where + '.hdr')._to_c(where + '.hdr'),
            'type': 32,
            'anchor': _int(self.anchor, 0, 255, where + '.anchor'),
            'flags': _flags(self.flags, 0x3, 'TdoaFlag', where + '.flags'),
            'slot': _int(self.slot, 0, 255, where + '.slot'),
            'slot_count': _int(self.slot_count, 1, 255, where + '.slot_count'),
            'slot_us': _int(self.slot_us, 1, 65535, where + '.slot_us'),
            'tx_time': _int(self.tx_time, 0, 1099511627775, where + '.tx_time'),
            'remote_count': _int(self.remote_count, 0, 8, where + '.remote_count'),
            'remotes': [_obj(v, TdoaRemote, f"{where}.remotes[{i}]")._to_c(f"{where}.remotes[{i}]")
                for i, v in enumerate(_seq(self.remotes, 8, where + '.remotes'))],
        }

    @classmethod
    def _from_c(cls, c: Any) -> UwbTdoa:
        return cls(
            MacHeader._from_c(c['hdr']),
            c['anchor'],
            _dec_flags(c['flags'], TdoaFlag, 0x3, _TDOA_FLAG_CACHE, 'UwbTdoa.flags'),
            c['slot'],
            _dec_min(c['slot_count'], 1, 'UwbTdoa.slot_count'),
            _dec_min(c['slot_us'], 1, 'UwbTdoa.slot_us'),
            _dec_max(c['tx_time'], 1099511627775, 'UwbTdoa.tx_time'),
            _dec_max(c['remote_count'], 8, 'UwbTdoa.remote_count'),
            tuple([TdoaRemote._from_c(v) for v in c['remotes']]),
        )


_CS_APP_POLL = Struct(
    'type' / Int8ul,
    'what' / Int8ul,
    'page' / Int8ul,
    'seen_seq' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class AppPoll:
    """host -> Crazyflie: ask for one reply (4 bytes on link app)."""

    what: PollKind = PollKind.DISTANCES
    page: int = 0  # page of a paged reply (distances, stats)
    seen_seq: int = 0  # distances: seq of the last reply of this page the host received; FRESH clears only for readings that reply carried

    ID: ClassVar[int] = 0x01  # AppType.POLL
    SIZE: ClassVar[int] = 4
    FINGERPRINT: ClassVar[int] = 0x5ce577c0
    CRC_EXTRA: ClassVar[int] = 0x0e
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_poll'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'what': 1, 'page': 2, 'seen_seq': 3}

    def encode(self) -> bytes:
        return _build(_CS_APP_POLL, self._to_c('AppPoll'), 'AppPoll')

    @classmethod
    def decode(cls, data: bytes) -> AppPoll:
        return cls._from_c(_parse(_CS_APP_POLL, _frame(data, cls), 'AppPoll'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 1,
            'what': _enum(self.what, _POLL_KIND_VALUES, 'PollKind', where + '.what'),
            'page': _int(self.page, 0, 255, where + '.page'),
            'seen_seq': _int(self.seen_seq, 0, 255, where + '.seen_seq'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppPoll:
        return cls(
            _dec_enum(c['what'], _POLL_KIND_BY_VALUE, 'PollKind', 'AppPoll.what'),
            c['page'],
            c['seen_seq'],
        )


_CS_APP_DISTANCES = Struct(
    'type' / Int8ul,
    'seq' / Int8ul,
    'page' / Int8ul,
    'anchor_total' / Int8ul,
    'newest_age_ms' / Int16ul,
    'entries' / Array(6, _CS_DISTANCE_ENTRY),
).compile()


@dataclass(frozen=True, slots=True)
class AppDistances:
    """Crazyflie -> host: one page of the onboard distance table (30 bytes on link app)."""

    seq: int = 0  # counts completed rangings (mod 256): unchanged means no new data
    page: int = 0
    anchor_total: int = 0  # anchors configured; pages = ceil(total / DISTANCES_PER_PAGE)
    newest_age_ms: int = 0  # age of the newest reading in the table, saturating
    entries: tuple[DistanceEntry, ...] = (DistanceEntry(),) * 6  # the anchors of this page, in configured order

    ID: ClassVar[int] = 0x81  # AppType.DISTANCES
    SIZE: ClassVar[int] = 30
    FINGERPRINT: ClassVar[int] = 0xa7bbe18c
    CRC_EXTRA: ClassVar[int] = 0x71
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_distances'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'seq': 1, 'page': 2, 'anchor_total': 3, 'newest_age_ms': 4, 'entries': 6}

    def encode(self) -> bytes:
        return _build(_CS_APP_DISTANCES, self._to_c('AppDistances'), 'AppDistances')

    @classmethod
    def decode(cls, data: bytes) -> AppDistances:
        return cls._from_c(_parse(_CS_APP_DISTANCES, _frame(data, cls), 'AppDistances'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 129,
            'seq': _int(self.seq, 0, 255, where + '.seq'),
            'page': _int(self.page, 0, 255, where + '.page'),
            'anchor_total': _int(self.anchor_total, 0, 16, where + '.anchor_total'),
            'newest_age_ms': _int(self.newest_age_ms, 0, 65535, where + '.newest_age_ms'),
            'entries': [_obj(v, DistanceEntry, f"{where}.entries[{i}]")._to_c(f"{where}.entries[{i}]")
                for i, v in enumerate(_seq(self.entries, 6, where + '.entries'))],
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppDistances:
        return cls(
            c['seq'],
            c['page'],
            _dec_max(c['anchor_total'], 16, 'AppDistances.anchor_total'),
            c['newest_age_ms'],
            tuple([DistanceEntry._from_c(v) for v in c['entries']]),
        )


_CS_APP_ATTITUDE = Struct(
    'type' / Int8ul,
    'seq' / Int16ul,
    't_ms' / Int32ul,
    'roll_deg' / Float32l,
    'pitch_deg' / Float32l,
    'yaw_deg' / Float32l,
).compile()


@dataclass(frozen=True, slots=True)
class AppAttitude:
    """Crazyflie -> host: onboard attitude estimate (seed 5.2.2: pitch sign inverted onboard) (19 bytes on link app)."""

    seq: int = 0
    t_ms: int = 0  # onboard time of the estimate
    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    yaw_deg: float = 0.0

    ID: ClassVar[int] = 0x82  # AppType.ATTITUDE
    SIZE: ClassVar[int] = 19
    FINGERPRINT: ClassVar[int] = 0x82003676
    CRC_EXTRA: ClassVar[int] = 0xc2
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_attitude'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'seq': 1, 't_ms': 3, 'roll_deg': 7, 'pitch_deg': 11, 'yaw_deg': 15}

    def encode(self) -> bytes:
        return _build(_CS_APP_ATTITUDE, self._to_c('AppAttitude'), 'AppAttitude')

    @classmethod
    def decode(cls, data: bytes) -> AppAttitude:
        return cls._from_c(_parse(_CS_APP_ATTITUDE, _frame(data, cls), 'AppAttitude'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 130,
            'seq': _int(self.seq, 0, 65535, where + '.seq'),
            't_ms': _int(self.t_ms, 0, 4294967295, where + '.t_ms'),
            'roll_deg': _float(self.roll_deg, None, None, _PACK_F32, where + '.roll_deg'),
            'pitch_deg': _float(self.pitch_deg, None, None, _PACK_F32, where + '.pitch_deg'),
            'yaw_deg': _float(self.yaw_deg, None, None, _PACK_F32, where + '.yaw_deg'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppAttitude:
        return cls(c['seq'], c['t_ms'], c['roll_deg'], c['pitch_deg'], c['yaw_deg'])


_CS_APP_STATS = Struct(
    'type' / Int8ul,
    'page' / Int8ul,
    'anchor_total' / Int8ul,
    'entries' / Array(2, _CS_STATS_ENTRY),
).compile()


@dataclass(frozen=True, slots=True)
class AppStats:
    """Crazyflie -> host: ranging statistics, two anchors per page (29 bytes on link app)."""

    page: int = 0
    anchor_total: int = 0
    entries: tuple[StatsEntry, ...] = (StatsEntry(),) * 2

    ID: ClassVar[int] = 0x83  # AppType.STATS
    SIZE: ClassVar[int] = 29
    FINGERPRINT: ClassVar[int] = 0xace3500f
    CRC_EXTRA: ClassVar[int] = 0x10
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_stats'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'page': 1, 'anchor_total': 2, 'entries': 3}

    def encode(self) -> bytes:
        return _build(_CS_APP_STATS, self._to_c('AppStats'), 'AppStats')

    @classmethod
    def decode(cls, data: bytes) -> AppStats:
        return cls._from_c(_parse(_CS_APP_STATS, _frame(data, cls), 'AppStats'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 131,
            'page': _int(self.page, 0, 255, where + '.page'),
            'anchor_total': _int(self.anchor_total, 0, 16, where + '.anchor_total'),
            'entries': [_obj(v, StatsEntry, f"{where}.entries[{i}]")._to_c(f"{where}.entries[{i}]")
                for i, v in enumerate(_seq(self.entries, 2, where + '.entries'))],
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppStats:
        return cls(
            c['page'],
            _dec_max(c['anchor_total'], 16, 'AppStats.anchor_total'),
            tuple([StatsEntry._from_c(v) for v in c['entries']]),
        )


_CS_APP_CONFIG_SET = Struct(
    'type' / Int8ul,
    'anchor_count' / Int8ul,
    'anchor_ids' / Array(16, Int8ul),
    'threshold_mm' / Int16ul,
    'rho_permille' / Int16ul,
    'slot_count' / Int8ul,
    'slot' / Int8ul,
    'proto_version' / Int16ul,
    'mode' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class AppConfigSet:
    """host -> Crazyflie: anchors to range, the onboard eq. 5.2 settings, the time slot and the mode (TWR or TDoA); answered by app_config (27 bytes on link app)."""

    anchor_count: int = 1
    anchor_ids: tuple[int, ...] = (0,) * 16  # anchor ids 0-255 in ranging order, no repeats; the first anchor_count are used
    threshold_mm: int = 0  # eq. 5.2 delta-d; 0 disables the onboard correction
    rho_permille: int = 0  # eq. 5.2 rho in 1/1000
    slot_count: int = 0  # TWR time slots of the room; 0: no slots
    slot: int = 0  # this Crazyflie's slot, below slot_count (0 without slots); config_set: SLOT_AUTO takes it from the radio address
    proto_version: int = 0  # spec version of the sender
    mode: TagMode = TagMode.TWR  # TWR: range the anchors (distances pages); TDOA: listen (TDoA pages); the anchors, eq. 5.2 and slot settings are kept for TWR either way

    ID: ClassVar[int] = 0x02  # AppType.CONFIG_SET
    SIZE: ClassVar[int] = 27
    FINGERPRINT: ClassVar[int] = 0x68353798
    CRC_EXTRA: ClassVar[int] = 0xf2
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_config_set'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'anchor_count': 1, 'anchor_ids': 2, 'threshold_mm': 18, 'rho_permille': 20, 'slot_count': 22, 'slot': 23, 'proto_version': 24, 'mode': 26}

    def encode(self) -> bytes:
        return _build(_CS_APP_CONFIG_SET, self._to_c('AppConfigSet'), 'AppConfigSet')

    @classmethod
    def decode(cls, data: bytes) -> AppConfigSet:
        return cls._from_c(_parse(_CS_APP_CONFIG_SET, _frame(data, cls), 'AppConfigSet'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 2,
            'anchor_count': _int(self.anchor_count, 1, 16, where + '.anchor_count'),
            'anchor_ids': [_int(v, 0, 255, f"{where}.anchor_ids[{i}]")
                for i, v in enumerate(_seq(self.anchor_ids, 16, where + '.anchor_ids'))],
            'threshold_mm': _int(self.threshold_mm, 0, 65535, where + '.threshold_mm'),
            'rho_permille': _int(self.rho_permille, 0, 1000, where + '.rho_permille'),
            'slot_count': _int(self.slot_count, 0, 16, where + '.slot_count'),
            'slot': _int(self.slot, 0, 255, where + '.slot'),
            'proto_version': _int(self.proto_version, 0, 65535, where + '.proto_version'),
            'mode': _enum(self.mode, _TAG_MODE_VALUES, 'TagMode', where + '.mode'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppConfigSet:
        return cls(
            _dec_range(c['anchor_count'], 1, 16, 'AppConfigSet.anchor_count'),
            tuple(c['anchor_ids']),
            c['threshold_mm'],
            _dec_max(c['rho_permille'], 1000, 'AppConfigSet.rho_permille'),
            _dec_max(c['slot_count'], 16, 'AppConfigSet.slot_count'),
            c['slot'],
            c['proto_version'],
            _dec_enum(c['mode'], _TAG_MODE_BY_VALUE, 'TagMode', 'AppConfigSet.mode'),
        )


_CS_APP_CONFIG = Struct(
    'type' / Int8ul,
    'anchor_count' / Int8ul,
    'anchor_ids' / Array(16, Int8ul),
    'threshold_mm' / Int16ul,
    'rho_permille' / Int16ul,
    'slot_count' / Int8ul,
    'slot' / Int8ul,
    'proto_version' / Int16ul,
    'mode' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class AppConfig:
    """Crazyflie -> host: the configuration in force (27 bytes on link app)."""

    anchor_count: int = 1
    anchor_ids: tuple[int, ...] = (0,) * 16  # anchor ids 0-255 in ranging order, no repeats; the first anchor_count are used
    threshold_mm: int = 0  # eq. 5.2 delta-d; 0 disables the onboard correction
    rho_permille: int = 0  # eq. 5.2 rho in 1/1000
    slot_count: int = 0  # TWR time slots of the room; 0: no slots
    slot: int = 0  # this Crazyflie's slot, below slot_count (0 without slots); config_set: SLOT_AUTO takes it from the radio address
    proto_version: int = 0  # spec version of the sender
    mode: TagMode = TagMode.TWR  # TWR: range the anchors (distances pages); TDOA: listen (TDoA pages); the anchors, eq. 5.2 and slot settings are kept for TWR either way

    ID: ClassVar[int] = 0x84  # AppType.CONFIG
    SIZE: ClassVar[int] = 27
    FINGERPRINT: ClassVar[int] = 0xc51f041c
    CRC_EXTRA: ClassVar[int] = 0xc2
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_config'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'anchor_count': 1, 'anchor_ids': 2, 'threshold_mm': 18, 'rho_permille': 20, 'slot_count': 22, 'slot': 23, 'proto_version': 24, 'mode': 26}

    def encode(self) -> bytes:
        return _build(_CS_APP_CONFIG, self._to_c('AppConfig'), 'AppConfig')

    @classmethod
    def decode(cls, data: bytes) -> AppConfig:
        return cls._from_c(_parse(_CS_APP_CONFIG, _frame(data, cls), 'AppConfig'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 132,
            'anchor_count': _int(self.anchor_count, 1, 16, where + '.anchor_count'),
            'anchor_ids': [_int(v, 0, 255, f"{where}.anchor_ids[{i}]")
                for i, v in enumerate(_seq(self.anchor_ids, 16, where + '.anchor_ids'))],
            'threshold_mm': _int(self.threshold_mm, 0, 65535, where + '.threshold_mm'),
            'rho_permille': _int(self.rho_permille, 0, 1000, where + '.rho_permille'),
            'slot_count': _int(self.slot_count, 0, 16, where + '.slot_count'),
            'slot': _int(self.slot, 0, 255, where + '.slot'),
            'proto_version': _int(self.proto_version, 0, 65535, where + '.proto_version'),
            'mode': _enum(self.mode, _TAG_MODE_VALUES, 'TagMode', where + '.mode'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppConfig:
        return cls(
            _dec_range(c['anchor_count'], 1, 16, 'AppConfig.anchor_count'),
            tuple(c['anchor_ids']),
            c['threshold_mm'],
            _dec_max(c['rho_permille'], 1000, 'AppConfig.rho_permille'),
            _dec_max(c['slot_count'], 16, 'AppConfig.slot_count'),
            c['slot'],
            c['proto_version'],
            _dec_enum(c['mode'], _TAG_MODE_BY_VALUE, 'TagMode', 'AppConfig.mode'),
        )


_CS_APP_TDOA = Struct(
    'type' / Int8ul,
    'latch' / Int8ul,
    'page' / Int8ul,
    'fresh_total' / Int8ul,
    'entries' / Array(4, _CS_TDOA_ENTRY),
).compile()


@dataclass(frozen=True, slots=True)
class AppTdoa:
    """Crazyflie -> host: one page of the latched TDoA table; a poll of page 0 latches it (28 bytes on link app)."""

    latch: int = 0  # counts latches (mod 256): every page of one latch has the same value
    page: int = 0
    fresh_total: int = 0  # pairs with new measurements in this latch; pages = ceil(total / 4)
    entries: tuple[TdoaEntry, ...] = (TdoaEntry(),) * 4  # fresh pairs page*4 .. page*4+3 of the latch

    ID: ClassVar[int] = 0x85  # AppType.TDOA
    SIZE: ClassVar[int] = 28
    FINGERPRINT: ClassVar[int] = 0xf852809d
    CRC_EXTRA: ClassVar[int] = 0xb7
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_tdoa'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'latch': 1, 'page': 2, 'fresh_total': 3, 'entries': 4}

    def encode(self) -> bytes:
        return _build(_CS_APP_TDOA, self._to_c('AppTdoa'), 'AppTdoa')

    @classmethod
    def decode(cls, data: bytes) -> AppTdoa:
        return cls._from_c(_parse(_CS_APP_TDOA, _frame(data, cls), 'AppTdoa'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 133,
            'latch': _int(self.latch, 0, 255, where + '.latch'),
            'page': _int(self.page, 0, 255, where + '.page'),
            'fresh_total': _int(self.fresh_total, 0, 16, where + '.fresh_total'),
            'entries': [_obj(v, TdoaEntry, f"{where}.entries[{i}]")._to_c(f"{where}.entries[{i}]")
                for i, v in enumerate(_seq(self.entries, 4, where + '.entries'))],
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppTdoa:
        return cls(
            c['latch'],
            c['page'],
            _dec_max(c['fresh_total'], 16, 'AppTdoa.fresh_total'),
            tuple([TdoaEntry._from_c(v) for v in c['entries']]),
        )


_CS_APP_ERROR = Struct(
    'type' / Int8ul,
    'code' / Int16sl,
    'request_type' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class AppError:
    """Crazyflie -> host: a request was refused (4 bytes on link app)."""

    code: int = 0  # an `errors` code
    request_type: int = 0

    ID: ClassVar[int] = 0xee  # AppType.ERROR
    SIZE: ClassVar[int] = 4
    FINGERPRINT: ClassVar[int] = 0x6c073282
    CRC_EXTRA: ClassVar[int] = 0xdb
    LINK: ClassVar[str] = 'app'
    NAME: ClassVar[str] = 'app_error'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'code': 1, 'request_type': 3}

    def encode(self) -> bytes:
        return _build(_CS_APP_ERROR, self._to_c('AppError'), 'AppError')

    @classmethod
    def decode(cls, data: bytes) -> AppError:
        return cls._from_c(_parse(_CS_APP_ERROR, _frame(data, cls), 'AppError'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 238,
            'code': _int(self.code, -32768, 32767, where + '.code'),
            'request_type': _int(self.request_type, 0, 255, where + '.request_type'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> AppError:
        return cls(c['code'], c['request_type'])


_CS_SERIAL_START_LOCALIZE = Struct(
    'type' / Int8ul,
    'session' / Int8ul,
    'rangings' / Int8ul,
    'anchor_count' / Int8ul,
    'anchor_ids' / Array(16, Int8ul),
    'pair_timeout_ms' / Int16ul,
).compile()


@dataclass(frozen=True, slots=True)
class SerialStartLocalize:
    """host -> base: start anchor self-localization (22 bytes on link serial)."""

    session: int = 0
    rangings: int = 1  # rangings per anchor pair
    anchor_count: int = 1
    anchor_ids: tuple[int, ...] = (0,) * 16  # strictly ascending (the token's order); the first anchor_count are used
    pair_timeout_ms: int = 1  # give up on a silent anchor after this long

    ID: ClassVar[int] = 0x01  # SerialType.START_LOCALIZE
    SIZE: ClassVar[int] = 22
    FINGERPRINT: ClassVar[int] = 0xda03a30c
    CRC_EXTRA: ClassVar[int] = 0x76
    LINK: ClassVar[str] = 'serial'
    NAME: ClassVar[str] = 'serial_start_localize'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'session': 1, 'rangings': 2, 'anchor_count': 3, 'anchor_ids': 4, 'pair_timeout_ms': 20}

    def encode(self) -> bytes:
        return _build(_CS_SERIAL_START_LOCALIZE, self._to_c('SerialStartLocalize'), 'SerialStartLocalize')

    @classmethod
    def decode(cls, data: bytes) -> SerialStartLocalize:
        return cls._from_c(_parse(_CS_SERIAL_START_LOCALIZE, _frame(data, cls), 'SerialStartLocalize'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 1,
            'session': _int(self.session, 0, 255, where + '.session'),
            'rangings': _int(self.rangings, 1, 255, where + '.rangings'),
            'anchor_count': _int(self.anchor_count, 1, 16, where + '.anchor_count'),
            'anchor_ids': [_int(v, 0, 255, f"{where}.anchor_ids[{i}]")
                for i, v in enumerate(_seq(self.anchor_ids, 16, where + '.anchor_ids'))],
            'pair_timeout_ms': _int(self.pair_timeout_ms, 1, 65535, where + '.pair_timeout_ms'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> SerialStartLocalize:
        return cls(
            c['session'],
            _dec_min(c['rangings'], 1, 'SerialStartLocalize.rangings'),
            _dec_range(c['anchor_count'], 1, 16, 'SerialStartLocalize.anchor_count'),
            tuple(c['anchor_ids']),
            _dec_min(c['pair_timeout_ms'], 1, 'SerialStartLocalize.pair_timeout_ms'),
        )


_CS_SERIAL_STATUS_REQUEST = Struct(
    'type' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class SerialStatusRequest:
    """host -> base: ask for a status frame (1 byte on link serial)."""

    ID: ClassVar[int] = 0x02  # SerialType.STATUS_REQUEST
    SIZE: ClassVar[int] = 1
    FINGERPRINT: ClassVar[int] = 0x6987d545
    CRC_EXTRA: ClassVar[int] = 0x7e
    LINK: ClassVar[str] = 'serial'
    NAME: ClassVar[str] = 'serial_status_request'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {}

    def encode(self) -> bytes:
        return _build(_CS_SERIAL_STATUS_REQUEST, self._to_c('SerialStatusRequest'), 'SerialStatusRequest')

    @classmethod
    def decode(cls, data: bytes) -> SerialStatusRequest:
        return cls._from_c(_parse(_CS_SERIAL_STATUS_REQUEST, _frame(data, cls), 'SerialStatusRequest'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 2,
        }

    @classmethod
    def _from_c(cls, c: Any) -> SerialStatusRequest:
        return cls()


_CS_SERIAL_ANCHOR_RANGE = Struct(
    'type' / Int8ul,
    'session' / Int8ul,
    'initiator' / Int8ul,
    'responder' / Int8ul,
    'index' / Int8ul,
    'distance_mm' / Int32sl,
).compile()


@dataclass(frozen=True, slots=True)
class SerialAnchorRange:
    """base -> host: one anchor-to-anchor ranging, forwarded (9 bytes on link serial)."""

    session: int = 0
    initiator: int = 0  # anchor id
    responder: int = 0  # anchor id
    index: int = 0
    distance_mm: int = 0  # 0 = failed ranging

    ID: ClassVar[int] = 0x81  # SerialType.ANCHOR_RANGE
    SIZE: ClassVar[int] = 9
    FINGERPRINT: ClassVar[int] = 0x99e8f463
    CRC_EXTRA: ClassVar[int] = 0xe6
    LINK: ClassVar[str] = 'serial'
    NAME: ClassVar[str] = 'serial_anchor_range'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'session': 1, 'initiator': 2, 'responder': 3, 'index': 4, 'distance_mm': 5}

    def encode(self) -> bytes:
        return _build(_CS_SERIAL_ANCHOR_RANGE, self._to_c('SerialAnchorRange'), 'SerialAnchorRange')

    @classmethod
    def decode(cls, data: bytes) -> SerialAnchorRange:
        return cls._from_c(_parse(_CS_SERIAL_ANCHOR_RANGE, _frame(data, cls), 'SerialAnchorRange'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 129,
            'session': _int(self.session, 0, 255, where + '.session'),
            'initiator': _int(self.initiator, 0, 255, where + '.initiator'),
            'responder': _int(self.responder, 0, 255, where + '.responder'),
            'index': _int(self.index, 0, 255, where + '.index'),
            'distance_mm': _int(self.distance_mm, -2147483648, 2147483647, where + '.distance_mm'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> SerialAnchorRange:
        return cls(c['session'], c['initiator'], c['responder'], c['index'], c['distance_mm'])


_CS_SERIAL_LOCALIZE_DONE = Struct(
    'type' / Int8ul,
    'session' / Int8ul,
    'anchor' / Int8ul,
    'answered_mask' / Int16ul,
    'missing_mask' / Int16ul,
    'end' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class SerialLocalizeDone:
    """base -> host: an anchor finished its turn (TURN), or the whole sequence is over (COMPLETE, GAVE_UP) (8 bytes on link serial)."""

    session: int = 0
    anchor: int = 0  # the anchor whose turn ended (COMPLETE: the last holder; GAVE_UP: 0, no anchor)
    answered_mask: int = 0  # bit i: the request's anchor_ids[i] answered (final: held the token)
    missing_mask: int = 0  # bit i: the request's anchor_ids[i] never answered (final: never held it)
    end: LocalizeEnd = LocalizeEnd.TURN

    ID: ClassVar[int] = 0x82  # SerialType.LOCALIZE_DONE
    SIZE: ClassVar[int] = 8
    FINGERPRINT: ClassVar[int] = 0xc83bbbad
    CRC_EXTRA: ClassVar[int] = 0xe5
    LINK: ClassVar[str] = 'serial'
    NAME: ClassVar[str] = 'serial_localize_done'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'session': 1, 'anchor': 2, 'answered_mask': 3, 'missing_mask': 5, 'end': 7}

    def encode(self) -> bytes:
        return _build(_CS_SERIAL_LOCALIZE_DONE, self._to_c('SerialLocalizeDone'), 'SerialLocalizeDone')

    @classmethod
    def decode(cls, data: bytes) -> SerialLocalizeDone:
        return cls._from_c(_parse(_CS_SERIAL_LOCALIZE_DONE, _frame(data, cls), 'SerialLocalizeDone'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 130,
            'session': _int(self.session, 0, 255, where + '.session'),
            'anchor': _int(self.anchor, 0, 255, where + '.anchor'),
            'answered_mask': _int(self.answered_mask, 0, 65535, where + '.answered_mask'),
            'missing_mask': _int(self.missing_mask, 0, 65535, where + '.missing_mask'),
            'end': _enum(self.end, _LOCALIZE_END_VALUES, 'LocalizeEnd', where + '.end'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> SerialLocalizeDone:
        return cls(
            c['session'],
            c['anchor'],
            c['answered_mask'],
            c['missing_mask'],
            _dec_enum(c['end'], _LOCALIZE_END_BY_VALUE, 'LocalizeEnd', 'SerialLocalizeDone.end'),
        )


_CS_SERIAL_STATUS = Struct(
    'type' / Int8ul,
    'state' / Int8ul,
    'proto_version' / Int16ul,
    'spec_hash' / Int32ul,
    'uptime_ms' / Int32ul,
    'uwb_rx' / Int32ul,
    'uwb_tx' / Int32ul,
    'serial_errors' / Int32ul,
).compile()


@dataclass(frozen=True, slots=True)
class SerialStatus:
    """base -> host: health of the base station (24 bytes on link serial)."""

    state: BaseState = BaseState.IDLE
    proto_version: int = 0
    spec_hash: int = 0
    uptime_ms: int = 0
    uwb_rx: int = 0
    uwb_tx: int = 0
    serial_errors: int = 0  # frames dropped for framing or CRC errors

    ID: ClassVar[int] = 0x83  # SerialType.STATUS
    SIZE: ClassVar[int] = 24
    FINGERPRINT: ClassVar[int] = 0x0930bdb7
    CRC_EXTRA: ClassVar[int] = 0x33
    LINK: ClassVar[str] = 'serial'
    NAME: ClassVar[str] = 'serial_status'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'state': 1, 'proto_version': 2, 'spec_hash': 4, 'uptime_ms': 8, 'uwb_rx': 12, 'uwb_tx': 16, 'serial_errors': 20}

    def encode(self) -> bytes:
        return _build(_CS_SERIAL_STATUS, self._to_c('SerialStatus'), 'SerialStatus')

    @classmethod
    def decode(cls, data: bytes) -> SerialStatus:
        return cls._from_c(_parse(_CS_SERIAL_STATUS, _frame(data, cls), 'SerialStatus'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 131,
            'state': _enum(self.state, _BASE_STATE_VALUES, 'BaseState', where + '.state'),
            'proto_version': _int(self.proto_version, 0, 65535, where + '.proto_version'),
            'spec_hash': _int(self.spec_hash, 0, 4294967295, where + '.spec_hash'),
            'uptime_ms': _int(self.uptime_ms, 0, 4294967295, where + '.uptime_ms'),
            'uwb_rx': _int(self.uwb_rx, 0, 4294967295, where + '.uwb_rx'),
            'uwb_tx': _int(self.uwb_tx, 0, 4294967295, where + '.uwb_tx'),
            'serial_errors': _int(self.serial_errors, 0, 4294967295, where + '.serial_errors'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> SerialStatus:
        return cls(
            _dec_enum(c['state'], _BASE_STATE_BY_VALUE, 'BaseState', 'SerialStatus.state'),
            c['proto_version'],
            c['spec_hash'],
            c['uptime_ms'],
            c['uwb_rx'],
            c['uwb_tx'],
            c['serial_errors'],
        )


_CS_SERIAL_ERROR = Struct(
    'type' / Int8ul,
    'code' / Int16sl,
    'request_type' / Int8ul,
).compile()


@dataclass(frozen=True, slots=True)
class SerialError:
    """base -> host: a request failed (4 bytes on link serial)."""

    code: int = 0
    request_type: int = 0

    ID: ClassVar[int] = 0xee  # SerialType.ERROR
    SIZE: ClassVar[int] = 4
    FINGERPRINT: ClassVar[int] = 0x20ff0552
    CRC_EXTRA: ClassVar[int] = 0x88
    LINK: ClassVar[str] = 'serial'
    NAME: ClassVar[str] = 'serial_error'
    TYPE_OFFSET: ClassVar[int] = 0
    OFFSETS: ClassVar[dict[str, int]] = {'code': 1, 'request_type': 3}

    def encode(self) -> bytes:
        return _build(_CS_SERIAL_ERROR, self._to_c('SerialError'), 'SerialError')

    @classmethod
    def decode(cls, data: bytes) -> SerialError:
        return cls._from_c(_parse(_CS_SERIAL_ERROR, _frame(data, cls), 'SerialError'))

    def _to_c(self, where: str) -> dict[str, Any]:
        return {
            'type': 238,
            'code': _int(self.code, -32768, 32767, where + '.code'),
            'request_type': _int(self.request_type, 0, 255, where + '.request_type'),
        }

    @classmethod
    def _from_c(cls, c: Any) -> SerialError:
        return cls(c['code'], c['request_type'])


UwbMessage = Union[UwbPing, UwbAnswer, UwbFinal, UwbReport, UwbLocalize, UwbLocalizeAck, UwbAnchorRange, UwbLocalizeDone, UwbTdoa]
AppMessage = Union[AppPoll, AppDistances, AppAttitude, AppStats, AppConfigSet, AppConfig, AppTdoa, AppError]
SerialMessage = Union[SerialStartLocalize, SerialStatusRequest, SerialAnchorRange, SerialLocalizeDone, SerialStatus, SerialError]

MESSAGES: dict[str, dict[int, type]] = {
    'uwb': {0x01: UwbPing, 0x02: UwbAnswer, 0x03: UwbFinal, 0x04: UwbReport, 0x10: UwbLocalize, 0x11: UwbLocalizeAck, 0x12: UwbAnchorRange, 0x13: UwbLocalizeDone, 0x20: UwbTdoa},
    'app': {0x01: AppPoll, 0x81: AppDistances, 0x82: AppAttitude, 0x83: AppStats, 0x02: AppConfigSet, 0x84: AppConfig, 0x85: AppTdoa, 0xee: AppError},
    'serial': {0x01: SerialStartLocalize, 0x02: SerialStatusRequest, 0x81: SerialAnchorRange, 0x82: SerialLocalizeDone, 0x83: SerialStatus, 0xee: SerialError},
}


def decode_uwb(data: bytes) -> UwbMessage:
    """Decode one uwb message, whichever its type byte names."""
    data = _as_bytes(data, 'uwb message')
    if len(data) < 10:
        raise ProtocolError(ErrorCode.SHORT, f"uwb message: {len(data)} bytes, no type byte")
    cls: Any = MESSAGES['uwb'].get(data[9])
    if cls is None:
        raise ProtocolError(ErrorCode.TYPE, f"uwb message: unknown type 0x{data[9]:02x}")
    return cls.decode(data)  # type: ignore[no-any-return]


def decode_app(data: bytes) -> AppMessage:
    """Decode one app message, whichever its type byte names."""
    data = _as_bytes(data, 'app message')
    if len(data) < 1:
        raise ProtocolError(ErrorCode.SHORT, f"app message: {len(data)} bytes, no type byte")
    cls: Any = MESSAGES['app'].get(data[0])
    if cls is None:
        raise ProtocolError(ErrorCode.TYPE, f"app message: unknown type 0x{data[0]:02x}")
    return cls.decode(data)  # type: ignore[no-any-return]


def decode_serial(data: bytes) -> SerialMessage:
    """Decode one serial message, whichever its type byte names."""
    data = _as_bytes(data, 'serial message')
    if len(data) < 1:
        raise ProtocolError(ErrorCode.SHORT, f"serial message: {len(data)} bytes, no type byte")
    cls: Any = MESSAGES['serial'].get(data[0])
    if cls is None:
        raise ProtocolError(ErrorCode.TYPE, f"serial message: unknown type 0x{data[0]:02x}")
    return cls.decode(data)  # type: ignore[no-any-return]


__all__ = [
    'PROTO_VERSION',
    'SPEC_HASH',
    'TICK_HZ',
    'TIMESTAMP_BITS',
    'SPEED_OF_LIGHT_MPS',
    'MAX_ANCHORS',
    'DISTANCES_PER_PAGE',
    'STATS_PER_PAGE',
    'AGE_SATURATION_MS',
    'PAN_ID',
    'ADDR_ANCHOR_BASE',
    'ADDR_TAG_BASE',
    'ADDR_BASE_STATION',
    'ADDR_BROADCAST',
    'FRAME_CONTROL_DATA',
    'TDOA_REMOTES',
    'TDOA_PER_PAGE',
    'TDOA_PAIRS',
    'MAX_SLOTS',
    'SLOT_AUTO',
    'PHASE_UNKNOWN',
    'PARAM_TAG_REPLY_TIMEOUT_US',
    'PARAM_TAG_RANGING_GAP_US',
    'PARAM_TAG_STALE_US',
    'PARAM_TAG_DEFAULT_ANCHORS',
    'PARAM_ANCHOR_FINAL_TIMEOUT_US',
    'PARAM_LOCALIZE_REPLY_TIMEOUT_US',
    'PARAM_LOCALIZE_RANGING_GAP_US',
    'PARAM_LOCALIZE_ACK_TIMEOUT_US',
    'PARAM_LOCALIZE_TOKEN_TRIES',
    'PARAM_LOCALIZE_ATTEMPTS_PER_RANGING',
    'PARAM_LOCALIZE_TX_TIMEOUT_US',
    'PARAM_LOCALIZE_MCU_MARGIN_US',
    'PARAM_BASE_SILENCE_MARGIN_US',
    'PARAM_RADIO_RETRY_US',
    'PARAM_TDMA_SLOT_US',
    'PARAM_TDMA_GUARD_US',
    'PARAM_TDMA_EXCHANGE_US',
    'PARAM_TDMA_REPLY_TIMEOUT_US',
    'PARAM_TDMA_FINAL_CUTOFF_US',
    'PARAM_TDMA_TOLERANCE_US',
    'PARAM_TDMA_ANCHOR_GAIN_SHIFT',
    'PARAM_TDMA_ANCHOR_DISPUTES',
    'PARAM_TDMA_ANCHOR_HOLD_US',
    'PARAM_TDMA_TAG_HOLD_US',
    'PARAM_TDMA_TAG_LOST_RANGINGS',
    'PARAM_TDMA_DEFAULT_SLOTS',
    'PARAMETERS',
    'ErrorCode',
    'ProtocolError',
    'UwbType',
    'AppType',
    'PollKind',
    'TagMode',
    'SerialType',
    'BaseState',
    'LocalizeEnd',
    'DistFlag',
    'DIST_FLAG_ALL',
    'TdoaFlag',
    'TDOA_FLAG_ALL',
    'LinkInfo',
    'LINKS',
    'MacHeader',
    'DistanceEntry',
    'TdoaRemote',
    'TdoaEntry',
    'StatsEntry',
    'UwbPing',
    'UwbAnswer',
    'UwbFinal',
    'UwbReport',
    'UwbLocalize',
    'UwbLocalizeAck',
    'UwbAnchorRange',
    'UwbLocalizeDone',
    'UwbTdoa',
    'AppPoll',
    'AppDistances',
    'AppAttitude',
    'AppStats',
    'AppConfigSet',
    'AppConfig',
    'AppTdoa',
    'AppError',
    'SerialStartLocalize',
    'SerialStatusRequest',
    'SerialAnchorRange',
    'SerialLocalizeDone',
    'SerialStatus',
    'SerialError',
    'UwbMessage',
    'AppMessage',
    'SerialMessage',
    'MESSAGES',
    'decode_uwb',
    'decode_app',
    'decode_serial',
]
