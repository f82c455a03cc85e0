"""A uSD-card event log writer for the tests, written from the firmware's side and independent of
uwbloc.importers: it lays bytes out as crazyflie-firmware's usddeck.c does (usdWriteTask: the
header; usddeckWriteEventData: each event) for event triggers declared as in estimator.c
(EVENTTRIGGER payloads) with the log variables a config.txt adds (tools/usdlog/config_kalman.txt).
"""
from __future__ import annotations

import csv
import math
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class EventConfig:
    """One `on:<event>` section of config.txt as the firmware holds it."""
    type_id: int
    name: str
    payload: tuple[tuple[str, str], ...] = ()     # the trigger's payload: (name, struct letter)
    logvars: tuple[tuple[str, str], ...] = ()     # ("group.name", letter) lines under `on:`

    @property
    def letters(self) -> str:
        return "".join(t for _, t in self.payload + self.logvars)


def _floats(group: str, names: str | tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    return tuple((f"{group}.{n}", "f") for n in names)


# The ids are the triggers' indices in the firmware image: arbitrary, and different per build.
EST_TDOA = EventConfig(3, "estTDOA", (("idA", "B"), ("idB", "B"), ("distanceDiff", "f")))
EST_POSITION = EventConfig(4, "estPosition", (("source", "B"),), _floats("locSrv", "xyz"))
EST_POSE = EventConfig(5, "estPose", (), _floats("locSrv", ("x", "y", "z", "qx", "qy", "qz", "qw")))
EST_DISTANCE = EventConfig(6, "estDistance", (("id", "B"), ("distance", "f")))
EST_TOF = EventConfig(7, "estTOF", (), (("range.zrange", "H"),))
EST_GYROSCOPE = EventConfig(11, "estGyroscope", (), _floats("gyro", "xyz"))
EST_ACCELERATION = EventConfig(12, "estAcceleration", (), _floats("acc", "xyz"))
FIXED_FREQUENCY = EventConfig(0xFFFF, "fixedFrequency", (), _floats("stabilizer", ("roll", "pitch", "yaw")))


class LogWriter:
    """Bytes as the deck writes them: magic, version, the type table, events, CRC-32."""

    def __init__(self, configs: list[EventConfig], version: int = 2) -> None:
        self.version = version
        out = bytearray(b"\xbc")
        out += struct.pack("<HH", version, len(configs))
        for cfg in configs:
            out += struct.pack("<H", cfg.type_id) + cfg.name.encode() + b"\0"
            out += struct.pack("<H", len(cfg.payload) + len(cfg.logvars))
            for name, letter in cfg.payload + cfg.logvars:
                out += name.encode() + b"(" + letter.encode() + b")\0"   # usdWriteData(")", 2): ")" and NUL
        self.data = out
        self.header_end = len(out)
        self.event_ends: list[int] = []

    def event(self, cfg: EventConfig, t_us: int, *values: float | int) -> None:
        stamp = struct.pack("<Q", t_us) if self.version == 2 else struct.pack("<I", t_us // 1000)
        self.data += struct.pack("<H", cfg.type_id) + stamp + struct.pack("<" + cfg.letters, *values)
        self.event_ends.append(len(self.data))

    def finish(self) -> bytes:
        return bytes(self.data) + struct.pack("<I", zlib.crc32(self.data))


def float32(v: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", v))[0])


def quaternion_from_rpy_deg(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """(qx, qy, qz, qw) of ZYX Euler angles: yaw about z, then pitch about y, then roll about x."""
    hr, hp, hy = (math.radians(a) / 2 for a in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = math.cos(hr), math.sin(hr), math.cos(hp), math.sin(hp), math.cos(hy), math.sin(hy)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def log_from_recording(folder: Path, drop_failed: bool = False) -> bytes:
    """A flight recording (`uwbloc sim --out`) as the Crazyflie would have logged it: each ranging
    an estDistance event, each truth row the estPose of the motion-capture pose sent to it. With
    `drop_failed`, failed rangings (distance 0) leave no event, as in the stock firmware."""
    events: list[tuple[int, int, EventConfig, tuple[float | int, ...]]] = []
    with open(folder / "ranges.csv", newline="") as f:
        for k, row in enumerate(csv.DictReader(f)):
            d = float(row["distance_m"])
            if drop_failed and d == 0:
                continue
            events.append((round(float(row["t_ms"]) * 1000), k, EST_DISTANCE, (int(row["anchor_id"]), d)))
    with open(folder / "truth.csv", newline="") as f:
        for k, row in enumerate(csv.DictReader(f)):
            pos = tuple(float(row[c]) for c in ("x_m", "y_m", "z_m"))
            q = quaternion_from_rpy_deg(*(float(row[c]) for c in ("roll_deg", "pitch_deg", "yaw_deg")))
            events.append((round(float(row["t_ms"]) * 1000), k, EST_POSE, (*pos, *q)))
    writer = LogWriter([EST_POSE, EST_DISTANCE, EST_ACCELERATION])
    for t_us, _, cfg, values in sorted(events, key=lambda e: (e[0], e[1])):
        writer.event(cfg, t_us, *values)
    return writer.finish()
