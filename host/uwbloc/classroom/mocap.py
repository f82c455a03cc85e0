"""Motion capture on the teacher (seed 4.1: Vicon -> teacher -> students).

A `MocapSource` hands out frames: every rigid body it sees, named as in the registry. The same
interface covers the real systems through the `motioncapture` package (Vicon, OptiTrack,
Qualisys, VRPN, and its `mock` type), and the simulated cameras of `uwbloc classroom --sim`.
The `MocapRelay` thread takes frames as they come and publishes each registered body to its
station; it also keeps the source's health (frame rate, age) for the dashboard.
"""
from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from .meters import RateMeter

log = logging.getLogger("uwbloc.classroom.mocap")

#: What `motioncapture.connect` knows (plus `mock`, which takes its rigid bodies as the argument).
SYSTEMS = ("vicon", "optitrack", "optitrack_closed_source", "qualisys", "vrpn", "nokov", "fzmotion", "mock")
#: A healthy system delivers 80-120 frames/s (Crazyswarm2 warns outside this band).
HEALTHY_RATE_HZ = (80.0, 120.0)


class MocapError(ValueError):
    """A motion-capture source cannot be named or opened (one line)."""


@dataclass(frozen=True)
class RigidBody:
    name: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]  # x, y, z, w


@dataclass(frozen=True)
class MocapFrame:
    t: float                                   # Unix time of the frame
    bodies: tuple[RigidBody, ...]


class MocapSource(Protocol):
    description: str

    def next_frame(self) -> MocapFrame | None:
        """Block until the next frame (None: the source has stopped for good)."""

    def close(self) -> None: ...


class MotionCaptureSource:
    """A system through the `motioncapture` package. Connecting to a real system may block until
    it answers, so it happens in the relay's thread, at the first frame."""

    def __init__(self, system: str, argument: str) -> None:
        if system not in SYSTEMS:
            raise MocapError(f"motion capture {system!r} is not one of {', '.join(SYSTEMS)}")
        if not argument:
            example = "mock:cf1(1,2,0.5,1,0,0,0)" if system == "mock" else f"{system}:192.168.1.5"
            raise MocapError(f"--mocap {system}: needs {'rigid bodies' if system == 'mock' else 'a host'}, "
                             f"e.g. {example}")
        self.system, self.argument = system, argument
        self.description = f"{system}:{argument}"
        self._mc: object | None = None
        self._closed = False

    def _connect(self) -> object:
        import motioncapture  # the library of IMRCLab, a compiled extension: only when a system is used

        cfg = {"rigid_bodies": self.argument} if self.system == "mock" else {"hostname": self.argument}
        try:
            return motioncapture.connect(self.system, cfg)
        except RuntimeError as e:
            raise MocapError(f"motion capture {self.description}: {e}") from None

    def next_frame(self) -> MocapFrame | None:
        if self._closed:
            return None
        if self._mc is None:
            self._mc = self._connect()
        mc = self._mc
        mc.waitForNextFrame()  # type: ignore[attr-defined]  # releases the GIL while it waits
        t = time.time()
        bodies = []
        for name, rb in mc.rigidBodies.items():  # type: ignore[attr-defined]
            p, q = rb.position, rb.rotation
            pos = (float(p[0]), float(p[1]), float(p[2]))
            if all(math.isfinite(v) for v in pos):  # an occluded body comes as NaN on some systems
                bodies.append(RigidBody(str(name), pos, (float(q.x), float(q.y), float(q.z), float(q.w))))
        return MocapFrame(t, tuple(bodies))

    def close(self) -> None:
        self._closed = True


def parse_mocap(text: str) -> MotionCaptureSource:
    """`TYPE:HOST` (vicon:192.168.1.5) or `mock:NAME(x,y,z,qw,qx,qy,qz);...`."""
    system, sep, arg = text.partition(":")
    if not sep:
        raise MocapError(f"--mocap {text!r}: expected TYPE:HOST, e.g. vicon:192.168.1.5 (types: {', '.join(SYSTEMS)})")
    return MotionCaptureSource(system.lower(), arg)


@dataclass
class MocapHealth:
    description: str
    rate_hz: float
    age_ms: float | None       # since the last frame (None before the first)
    frames: int
    bodies: int                # rigid bodies in the last frame
    error: str | None

    @property
    def healthy(self) -> bool:
        lo, hi = HEALTHY_RATE_HZ
        return self.error is None and lo <= self.rate_hz <= hi and self.age_ms is not None and self.age_ms < 100


class MocapRelay:
    """Takes frames from a source in its own thread and hands each to `on_frame`."""

    def __init__(self, source: MocapSource, on_frame: Callable[[MocapFrame], None]) -> None:
        self.source = source
        self.on_frame = on_frame
        self._rate = RateMeter(maxlen=256)
        self._frames = 0
        self._bodies = 0
        self._last: float | None = None
        self._error: str | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mocap relay", daemon=True)
        self.native_id: int | None = None

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        self.native_id = threading.get_native_id()
        while not self._stop.is_set():
            try:
                frame = self.source.next_frame()
            except MocapError as e:
                self._error = str(e)
                log.error("%s", e)
                return
            if frame is None:
                return
            now = time.monotonic()
            self._rate.add(now)
            self._frames += 1
            self._bodies = len(frame.bodies)
            self._last = now
            self.on_frame(frame)

    def health(self) -> MocapHealth:
        now = time.monotonic()
        age = (now - self._last) * 1e3 if self._last is not None else None
        return MocapHealth(self.source.description, self._rate.hz(now), age, self._frames, self._bodies, self._error)

    def stop(self) -> None:
        self._stop.set()
        self.source.close()
        self._thread.join(timeout=2.0)
