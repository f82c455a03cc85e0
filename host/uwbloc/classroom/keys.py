"""The classroom's key space on the bus (docs/classroom.md has the table).

    uwbloc/v1/teacher/uwb                 UwbState: anchors, uwb_allowed, calibrated (kept for late joiners)
    uwbloc/v1/teacher/assign/<cf>         Assignment: the Crazyflie's URI, student, flying area (kept)
    uwbloc/v1/mocap/<cf>                  MocapPose at the motion-capture rate (100 Hz)
    uwbloc/v1/srv/uwb                     query: the current UwbState (UWBManager, seed 4.3)
    uwbloc/v1/student/<cf>/alive          presence (liveliness) of the station flying <cf>
    uwbloc/v1/student/<cf>/pose           StationPose: the pose the LocalisationServer forwards
    uwbloc/v1/student/<cf>/status         StationStatus, twice a second and on every change
    uwbloc/v1/student/<cf>/event          AnchorEvent: an anchor misbehaving or recovering
    uwbloc/v1/student/<cf>/select         query (teacher only): set the station's "use UWB"

A station is named after the Crazyflie it flies (one student station per Crazyflie), and may
publish only under uwbloc/v1/student/<its name>/ (the router's access control). The `v1` is the
schema version: a change to any message that old readers would misread gets a new root.
"""
from __future__ import annotations

import re

VERSION = 1
ROOT = f"uwbloc/v{VERSION}"
TEACHER = f"{ROOT}/teacher"
SERVICES = f"{ROOT}/srv"
UWB_STATE = f"{TEACHER}/uwb"
UWB_SERVICE = f"{SERVICES}/uwb"
MOCAP = f"{ROOT}/mocap"
STUDENTS = f"{ROOT}/student"

# A name is one key chunk that is also a Zenoh user name and a file name: no wildcards, no
# separators, nothing that starts a verbatim chunk.
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,31}")
_KEY = re.compile(r"[A-Za-z0-9_-]+(/[A-Za-z0-9_@-]+)*")


class KeySpaceError(ValueError):
    """A name or key does not fit the key space (one line naming it)."""


def check_name(name: str) -> str:
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise KeySpaceError(f"name {name!r}: 1-32 letters, digits, '-' or '_', starting with a letter or digit")
    return name


def check_key(key: str) -> str:
    if not _KEY.fullmatch(key):
        raise KeySpaceError(f"key {key!r} is not a plain key (chunks of letters, digits, '-', '_')")
    return key


def station(cf: str) -> str:
    return f"{STUDENTS}/{check_name(cf)}"


def pose(cf: str) -> str:
    return f"{station(cf)}/pose"


def status(cf: str) -> str:
    return f"{station(cf)}/status"


def event(cf: str) -> str:
    return f"{station(cf)}/event"


def alive(cf: str) -> str:
    return f"{station(cf)}/alive"


def select(cf: str) -> str:
    return f"{station(cf)}/select"


def mocap(cf: str) -> str:
    return f"{MOCAP}/{check_name(cf)}"


def assignment(cf: str) -> str:
    return f"{TEACHER}/assign/{check_name(cf)}"


# Every station at once, for the teacher's subscriptions.
ALL_POSES = f"{STUDENTS}/*/pose"
ALL_STATUS = f"{STUDENTS}/*/status"
ALL_EVENTS = f"{STUDENTS}/*/event"
ALL_ALIVE = f"{STUDENTS}/*/alive"


def station_of(key: str) -> str | None:
    """The station name in uwbloc/v1/student/<cf>/..., or None for any other key."""
    parts = key.split("/")
    if len(parts) >= 4 and "/".join(parts[:3]) == STUDENTS:
        return parts[3]
    return None
