"""The onboard attitude, corrected (seed 5.2.2): the stock firmware reports pitch with the
opposite sign, and yaw relative to the heading the Crazyflie had at power-on."""
from __future__ import annotations

from dataclasses import dataclass

from uwbloc.configfile import opt


def _window(v: tuple[float, float]) -> str | None:
    return None if 0 <= v[0] <= v[1] else "must be [from, to] with 0 <= from <= to"


@dataclass(frozen=True)
class AttitudeSettings:
    """The onboard attitude's corrections (seed 5.2.2)."""

    invert_pitch: bool = opt(True, "the stock firmware reports pitch with the opposite sign: flip it")
    yaw_offset_deg: float = opt(0.0, "the Crazyflie's heading at power-on, measured once at set-up")
    yaw_setup_s: tuple[float, float] = opt(
        (0.0, 0.0), "[from, to] s after the first pose, flown straight along body x: the yaw offset is measured "
                    "then (yaw_setup.py) and replaces yaw_offset_deg; [0, 0]: not measured", _window)


@dataclass(frozen=True)
class Attitude:
    roll_deg: float
    pitch_deg: float
    yaw_deg: float


def correct(roll: float, pitch: float, yaw: float, s: AttitudeSettings) -> Attitude:
    yaw_world = (yaw + s.yaw_offset_deg + 180.0) % 360.0 - 180.0
    return Attitude(roll, -pitch if s.invert_pitch else pitch, yaw_world)
