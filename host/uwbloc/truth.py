"""Ground truth: a track of samples, and the one way poses are paired with it.

`TruthTrack` holds samples (times, positions, optionally roll/pitch/yaw) and interpolates them
linearly: positions directly, angles the short way round (a heading from 179 to -179 degrees
passes 180, not 0). Outside the track there is no truth (NaN, or None for one instant), nor,
when asked, across a gap between samples longer than a limit.

`TruthCache` emulates a motion-capture system on the simulator's truth function: samples at
200 Hz (seed ch. 5 cached Vicon at 200 Hz and paired it with each UWB update), paired with a
pose through the same interpolation, so the pairing itself adds no error (< 0.01 mm on our
paths).
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

Vec3 = tuple[float, float, float]

RATE_HZ = 200.0


def wrap_deg(x: np.ndarray) -> np.ndarray:
    """Angles in degrees into [-180, 180)."""
    return (x + 180.0) % 360.0 - 180.0


class TruthTrack:
    def __init__(self, t: ArrayLike, xyz: ArrayLike, rpy: ArrayLike | None = None) -> None:
        """t (N,) seconds, increasing; xyz (N, 3) metres; rpy (N, 3) degrees or None."""
        self.t = np.asarray(t, dtype=float)
        self.xyz = np.asarray(xyz, dtype=float).reshape(-1, 3)
        self.rpy = None if rpy is None else np.asarray(rpy, dtype=float).reshape(-1, 3)
        if len(self.t) != len(self.xyz) or (self.rpy is not None and len(self.rpy) != len(self.t)):
            raise ValueError("a truth track needs as many times as samples")

    def __len__(self) -> int:
        return len(self.t)

    def _interp(self, times: ArrayLike, values: np.ndarray) -> np.ndarray:
        x = np.atleast_1d(np.asarray(times, dtype=float))
        return np.column_stack([np.interp(x, self.t, values[:, i], left=np.nan, right=np.nan)
                                for i in range(values.shape[1])])

    def position_at(self, times: ArrayLike, max_gap_s: float = math.inf) -> np.ndarray:
        """(len(times), 3) positions; NaN outside the track, and between two samples more than
        `max_gap_s` apart (a gap in the motion capture is not bridged by a straight line)."""
        out = self._interp(times, self.xyz)
        if math.isfinite(max_gap_s) and len(self.t):
            x = np.atleast_1d(np.asarray(times, dtype=float))
            k = np.searchsorted(self.t, x, side="right")
            lo, hi = np.clip(k - 1, 0, len(self.t) - 1), np.clip(k, 0, len(self.t) - 1)
            out[(self.t[hi] - self.t[lo] > max_gap_s) & (x != self.t[lo])] = np.nan
        return out

    def attitude_at(self, times: ArrayLike) -> np.ndarray:
        """(len(times), 3) roll, pitch, yaw in [-180, 180) degrees; NaN outside the track."""
        if self.rpy is None:
            raise ValueError("this truth track has no attitude")
        unwrapped = np.degrees(np.unwrap(np.radians(self.rpy), axis=0))
        return wrap_deg(self._interp(times, unwrapped))

    def at(self, t: float) -> Vec3 | None:
        """The position at one instant; None outside the track."""
        if not self.t[0] <= t <= self.t[-1]:
            return None
        x, y, z = self.position_at(t)[0]
        return float(x), float(y), float(z)


class TruthCache:
    def __init__(self, truth: Callable[[float], tuple[Vec3, Vec3]], rate_hz: float = RATE_HZ) -> None:
        self._truth = truth
        self._dt = 1.0 / rate_hz
        self._cache: dict[int, tuple[Vec3, Vec3]] = {}

    def _sample(self, k: int) -> tuple[Vec3, Vec3]:
        s = self._cache.get(k)
        if s is None:
            s = self._truth(k * self._dt)
            self._cache[k] = s
            if len(self._cache) > 64:  # poses only ever ask for recent samples
                self._cache.pop(next(iter(self._cache)))
        return s

    def at(self, t: float) -> tuple[Vec3, Vec3]:
        """(position m, attitude deg) at time t, between the two samples around it."""
        k = math.floor(t / self._dt)
        (p0, a0), (p1, a1) = self._sample(k), self._sample(k + 1)
        t0, t1 = k * self._dt, (k + 1) * self._dt
        track = TruthTrack((t0, t1), (p0, p1), (a0, a1))
        t = min(max(t, t0), t1)  # k * dt may round to just above t
        x, y, z = track.position_at(t)[0]
        roll, pitch, yaw = track.attitude_at(t)[0]
        return (float(x), float(y), float(z)), (float(roll), float(pitch), float(yaw))
