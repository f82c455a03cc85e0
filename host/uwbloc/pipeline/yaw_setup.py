"""Measuring the onboard yaw's offset at set-up (seed 5.2.2: the stock firmware's yaw is relative
to the heading at power-on): the first seconds are flown straight along the Crazyflie's body x
axis, so the heading of the UWB track is the true yaw; its difference to the onboard yaw is the
offset. The track's heading is the principal direction of its positions (a line fit), signed
by the way it went."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MIN_TRACK_M = 0.3  # shorter than this, a heading is not measurable to a few degrees


@dataclass(frozen=True)
class YawMeasurement:
    offset_deg: float | None   # None: not measurable (the track was too short)
    track_m: float
    samples: int
    note: str


class YawSetup:
    def __init__(self, window_s: tuple[float, float]) -> None:
        """window_s: (from, to) seconds after the first pose."""
        self.window_s = window_s
        self._t0: float | None = None
        self._p: list[np.ndarray] = []
        self._yaw: list[float] = []
        self.result: YawMeasurement | None = None

    @property
    def done(self) -> bool:
        return self.result is not None

    def add(self, t: float, position: np.ndarray, onboard_yaw_deg: float | None) -> YawMeasurement | None:
        """One pose and the raw onboard yaw at that time; returns the measurement once the
        window has passed (then never again)."""
        if self.result is not None:
            return None
        if self._t0 is None:
            self._t0 = t
        since = t - self._t0
        if since >= self.window_s[1]:
            self.result = self._measure()
            return self.result
        if since >= self.window_s[0] and onboard_yaw_deg is not None and np.all(np.isfinite(position)):
            self._p.append(np.asarray(position[:2], dtype=float))
            self._yaw.append(math.radians(onboard_yaw_deg))
        return None

    def _measure(self) -> YawMeasurement:
        n = len(self._p)
        if n < 10:
            return YawMeasurement(None, 0.0, n, "too few poses with an attitude in the set-up window")
        p = np.asarray(self._p)
        centred = p - p.mean(axis=0)
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        direction = vt[0]
        along = centred @ direction
        track = float(along.max() - along.min())
        if track < MIN_TRACK_M:
            return YawMeasurement(None, track, n, f"the set-up track is {track:.2f} m long, under {MIN_TRACK_M} m")
        # sign: the direction the Crazyflie went (later poses further along)
        if np.polyfit(np.arange(n), along, 1)[0] < 0:
            direction = -direction
        heading = math.atan2(direction[1], direction[0])
        yaw = np.asarray(self._yaw)
        onboard = math.atan2(float(np.sin(yaw).mean()), float(np.cos(yaw).mean()))
        offset = (math.degrees(heading - onboard) + 180.0) % 360.0 - 180.0
        return YawMeasurement(offset, track, n, f"heading of a {track:.2f} m track against the onboard yaw")
