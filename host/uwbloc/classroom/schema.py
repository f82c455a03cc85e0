"""The classroom's messages: dataclasses, and one versioned encoding for all of them.

On the bus every payload is a UTF-8 JSON object `{"v": 1, "kind": "<kind>", ...fields}`: readable
from any language (a ROS 2 bridge, a controller in C++), checked field by field on the way in.
`decode(cls, data)` raises `MessageError` with a `reason` (oversized, malformed, version, kind,
field) and a one-line message; the receiver counts and drops, it never crashes. Within version 1
a reader ignores fields it does not know (new optional fields may be added); removing or changing
a field's meaning is a new version, with a new key root (`keys.ROOT`).
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, TypeVar

from uwbloc.protocol import ID_MAX, MAX_ANCHORS

from . import keys
from .areas import Area

SCHEMA_VERSION = keys.VERSION
#: No classroom message comes near this (MAX_ANCHORS = 16 anchors are ~1 KB); anything longer is refused unread.
MAX_MESSAGE_BYTES = 8192

SOURCES = ("mocap", "uwb")
STATION_SOURCES = ("mocap", "uwb", "none")
AREA_STATES = ("inside", "outside", "none")
ANCHOR_SOURCES = ("none", "calibration", "file")
LINK_STATES = ("waiting", "connecting", "ok", "lost")

Vec3 = tuple[float, float, float]


class MessageError(ValueError):
    """A payload is not a valid classroom message. `reason` is one of REASONS."""

    REASONS = ("oversized", "malformed", "version", "kind", "field")

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


# --- field checks: each takes the JSON value and returns the Python one, or raises

Check = Callable[[Any], Any]


def _bad(what: str) -> MessageError:
    return MessageError("field", what)


def num(v: Any) -> float:
    t = type(v)
    if (t is float or t is int) and math.isfinite(v):  # bool is not int here: type(True) is bool
        return float(v)
    raise _bad(f"{v!r} is not a finite number")


def integer(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise _bad(f"{v!r} is not an integer")
    return v


def count(v: Any) -> int:
    n = integer(v)
    if n < 0:
        raise _bad(f"{n} is negative")
    return n


def flag(v: Any) -> bool:
    if not isinstance(v, bool):
        raise _bad(f"{v!r} is not true or false")
    return v


def text(v: Any) -> str:
    if not isinstance(v, str) or len(v) > 512:
        raise _bad("not a string of at most 512 characters")
    return v


def name(v: Any) -> str:
    try:
        return keys.check_name(v)
    except keys.KeySpaceError as e:
        raise _bad(str(e)) from None


def one_of(choices: tuple[str, ...]) -> Check:
    def check(v: Any) -> str:
        if v not in choices:
            raise _bad(f"{v!r} is not one of {', '.join(choices)}")
        return str(v)
    return check


def vector(n: int) -> Check:
    def check(v: Any) -> tuple[float, ...]:
        if type(v) is not list or len(v) != n:
            raise _bad(f"expected {n} numbers")
        return tuple([num(x) for x in v])
    return check


def vec3(v: Any) -> Vec3:
    x, y, z = vector(3)(v)
    return (x, y, z)


def optional(check: Check) -> Check:
    return lambda v: None if v is None else check(v)


def anchor_id(v: Any) -> int:
    """An anchor id, 0-ID_MAX as the Crazyflie numbers them."""
    n = integer(v)
    if not 0 <= n <= ID_MAX:
        raise _bad(f"anchor id {n} is not 0-{ID_MAX}")
    return n


def _anchor_key(k: Any) -> int:
    """A JSON object key naming an anchor: its id in plain decimal ("7", not "07" or "+7")."""
    if not (isinstance(k, str) and k.isascii() and k.isdigit() and str(int(k)) == k and int(k) <= ID_MAX):
        raise _bad(f"anchor id {k!r} is not 0-{ID_MAX}")
    return int(k)


def anchor_map(v: Any) -> dict[int, Vec3]:
    if not isinstance(v, dict) or len(v) > MAX_ANCHORS:
        raise _bad(f"anchors: expected a mapping of at most {MAX_ANCHORS} ids to [x, y, z]")
    out: dict[int, Vec3] = {}
    for k, p in v.items():
        out[_anchor_key(k)] = vec3(p)
    return out


def condition_map(v: Any) -> dict[int, str]:
    if not isinstance(v, dict) or len(v) > MAX_ANCHORS:
        raise _bad("expected a mapping of anchor id to condition")
    return {_anchor_key(k): text(c) for k, c in v.items()}


def area_box(v: Any) -> Area | None:
    if v is None:
        return None
    if not isinstance(v, dict) or set(v) != {"min", "max"}:
        raise _bad("area: expected {min: [x, y, z], max: [x, y, z]}")
    try:
        return Area(vec3(v["min"]), vec3(v["max"]))
    except ValueError as e:
        if isinstance(e, MessageError):
            raise
        raise _bad(str(e)) from None


# --- encoding

_ABSENT = object()

T = TypeVar("T", bound="Message")


def _area_json(v: Any) -> Any:
    if isinstance(v, Area):
        return {"min": list(v.min), "max": list(v.max)}
    raise TypeError(f"{type(v).__name__} is not part of a classroom message")


# JSON writes tuples as arrays and integer keys as strings: only an Area needs a hand.
_ENCODER = json.JSONEncoder(separators=(",", ":"), allow_nan=False, default=_area_json)


class Message:
    KIND: ClassVar[str]
    CHECKS: ClassVar[Mapping[str, Check]]

    def encode(self) -> bytes:
        return _ENCODER.encode({"v": SCHEMA_VERSION, "kind": self.KIND, **self.__dict__}).encode()

    @classmethod
    def decode(cls: type[T], data: bytes) -> T:
        if len(data) > MAX_MESSAGE_BYTES:
            raise MessageError("oversized", f"{len(data)} bytes, more than {MAX_MESSAGE_BYTES}")
        try:
            d = json.loads(data)
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise MessageError("malformed", "not a JSON document") from None
        if not isinstance(d, dict):
            raise MessageError("malformed", "not a JSON object")
        if d.get("v") != SCHEMA_VERSION:
            raise MessageError("version", f"schema version {d.get('v')!r}, this side speaks {SCHEMA_VERSION}")
        if d.get("kind") != cls.KIND:
            raise MessageError("kind", f"a {d.get('kind')!r} message where {cls.KIND!r} belongs")
        values = {}
        optional = cls._optional()
        for fname, check in cls.CHECKS.items():
            v = d.get(fname, _ABSENT)
            if v is _ABSENT:
                if fname in optional:
                    continue
                raise MessageError("field", f"{cls.KIND}: missing field {fname!r}")
            try:
                values[fname] = check(v)
            except MessageError as e:
                raise MessageError("field", f"{cls.KIND}.{fname}: {e}") from None
        return cls(**values)

    @classmethod
    def _optional(cls) -> frozenset[str]:
        cached = cls.__dict__.get("_OPTIONAL")
        if cached is None:
            from dataclasses import MISSING
            cached = frozenset(f.name for f in fields(cls) if f.default is not MISSING  # type: ignore[arg-type]
                               or f.default_factory is not MISSING)
            cls._OPTIONAL = cached  # type: ignore[attr-defined]
        return cached


@dataclass(frozen=True)
class StationPose(Message):
    """What a station's LocalisationServer forwards to its controller (and the teacher)."""
    KIND = "pose"
    cf: str
    seq: int                        # counts every pose the station published, from 0
    t: float                        # Unix time (s) the pose is valid for
    sent: float                     # Unix time (s) it was published
    source: str                     # mocap | uwb
    position: Vec3                  # m, in the room's frame
    velocity: Vec3 | None = None    # m/s (UWB's motion model), None from motion capture
    attitude_deg: Vec3 | None = None  # roll, pitch, yaw (UWB: the Crazyflie's corrected estimate;
                                      # motion capture: from its quaternion)
    quaternion: tuple[float, float, float, float] | None = None  # x, y, z, w (motion capture)
    status: str = "ok"              # "ok" is safe to fly on; otherwise the estimator's reason
    fallback: bool = False          # UWB only because motion capture was lost
    area: str = "none"              # inside | outside | none (no area set)
    latency_ms: float = 0.0         # from the measurement to publication

    CHECKS = {"cf": name, "seq": count, "t": num, "sent": num, "source": one_of(SOURCES),
              "position": vector(3), "velocity": optional(vector(3)), "attitude_deg": optional(vector(3)),
              "quaternion": optional(vector(4)), "status": text, "fallback": flag, "area": one_of(AREA_STATES),
              "latency_ms": num}


@dataclass(frozen=True)
class MocapPose(Message):
    """One rigid body of one motion-capture frame, relayed by the teacher."""
    KIND = "mocap"
    cf: str
    seq: int                        # the frame number
    t: float                        # Unix time of the frame
    position: Vec3
    quaternion: tuple[float, float, float, float]  # x, y, z, w

    CHECKS = {"cf": name, "seq": count, "t": num, "position": vector(3), "quaternion": vector(4)}


@dataclass(frozen=True)
class UwbState(Message):
    """The UWBManager's state (seed 4.3): anchor positions and the two flags."""
    KIND = "uwb_state"
    revision: int                   # +1 on every change
    anchors: dict[int, Vec3] = field(default_factory=dict)  # empty: no positions yet
    uwb_allowed: bool = False
    calibrated: bool = False        # the positions come from a successful self-localization
    anchor_source: str = "none"     # none | calibration | file (offset and mirror only after calibration)
    changed: float = 0.0            # Unix time of the change

    CHECKS = {"revision": count, "anchors": anchor_map, "uwb_allowed": flag, "calibrated": flag,
              "anchor_source": one_of(ANCHOR_SOURCES), "changed": num}


@dataclass(frozen=True)
class Assignment(Message):
    """A Crazyflie of the registry, its student and its flying area (seed 3.3, 4.5)."""
    KIND = "assignment"
    cf: str
    address: str                    # radio address, 10 hex digits
    uri: str
    student: str = ""
    area: Area | None = None
    revision: int = 0
    slots: int | None = None        # the room's TWR time slots (None: the station's own settings)
    slot: int | None = None         # this Crazyflie's slot among them

    CHECKS = {"cf": name, "address": text, "uri": text, "student": text, "area": area_box, "revision": count,
              "slots": optional(count), "slot": optional(count)}


@dataclass(frozen=True)
class StationStatus(Message):
    """A station's state, twice a second and on every change."""
    KIND = "status"
    cf: str
    sent: float
    use_uwb: bool                   # the student's selection
    source: str                     # what the controller gets now: mocap | uwb | none
    fallback: bool = False
    uwb_allowed: bool = False       # as the station last heard it from the teacher
    uwb_revision: int = -1          # the UwbState revision the station runs on (-1: none yet)
    published: int = 0              # poses published so far
    pose_rate_hz: float = 0.0
    mocap_age_ms: float | None = None
    link: str = "waiting"           # its Crazyflie link: waiting (no anchors) | connecting | ok | lost
    uwb_rate_hz: float = 0.0        # the pipeline's own pose rate
    uwb_latency_ms: float | None = None
    anchors: dict[int, str] = field(default_factory=dict)  # anchor -> conditions the station sees
    refused: int = 0                # bus messages this station dropped (malformed, foreign, ...)
    message: str = ""
    slots: int = 0                  # the TWR time slots its deck runs in (0: none), as the deck reports
    slot: int = 0                   # its slot among them
    extpos_sent: int = 0            # poses handed to the Crazyflie's onboard estimator (student --extpos)

    CHECKS = {"cf": name, "sent": num, "use_uwb": flag, "source": one_of(STATION_SOURCES), "fallback": flag,
              "uwb_allowed": flag, "uwb_revision": integer, "published": count, "pose_rate_hz": num,
              "mocap_age_ms": optional(num), "link": one_of(LINK_STATES), "uwb_rate_hz": num,
              "uwb_latency_ms": optional(num), "anchors": condition_map, "refused": count, "message": text,
              "slots": count, "slot": count, "extpos_sent": count}


@dataclass(frozen=True)
class AnchorEvent(Message):
    """The pipeline's status analysis (seed 4.1.2) naming an anchor, forwarded to the teacher."""
    KIND = "anchor_event"
    cf: str
    t: float
    anchor: int
    event: str                      # dead | failing | biased | implausible | recovered
    message: str

    CHECKS = {"cf": name, "t": num, "anchor": anchor_id, "event": text, "message": text}


@dataclass(frozen=True)
class SelectRequest(Message):
    """The teacher relaying a student's "use UWB" tick to the station."""
    KIND = "select"
    use_uwb: bool

    CHECKS = {"use_uwb": flag}
