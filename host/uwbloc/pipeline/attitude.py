"""The onboard attitude, corrected (seed 5.2.2): the stock firmware reports pitch with the
opposite sign, and yaw relative to the heading the Crazyflie had at power-on."""
from __future__ import annotations

from dataclasses import dataclass

from uwbloc.configfile import opt


@dataclass(frozen=True)
class AttitudeSettings:
    """The onboard attitude's corrections (seed 5.2.2)."""

    invert_pitch: bool = opt(True, "the stock firmware reports pitch with the opposite sign: flip it")
    yaw_offset_deg: float = opt(0.0, "the Crazyflie's heading at power-on, measured once at set-up")


@dataclass(frozen=True)
class Attitude:
    roll_deg: float
    pitch_deg: float
    yaw_deg: float


def correct(roll: float, pitch: float, yaw: float, s: AttitudeSettings) -> Attitude:
    yaw_world = (yaw + s.yaw_offset_deg + 180.0) % 360.0 - 180.0
    return Attitude(roll, -pitch if s.invert_pitch else pitch, yaw_world)
