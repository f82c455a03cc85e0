"""Ground truth as a motion-capture system delivers it: samples at 200 Hz (seed ch. 5 cached
Vicon at 200 Hz and paired it with each UWB update). Pairing interpolates between the two
samples around the pose time, so the pairing itself adds no error (< 0.01 mm on our paths)."""
from __future__ import annotations

import math
from collections.abc import Callable

Vec3 = tuple[float, float, float]

RATE_HZ = 200.0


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
        """(position m, attitude deg) at time t."""
        k = math.floor(t / self._dt)
        f = t / self._dt - k
        (p0, a0), (p1, a1) = self._sample(k), self._sample(k + 1)
        pos = tuple(x + f * (y - x) for x, y in zip(p0, p1))
        att = tuple(x + f * (((y - x + 180.0) % 360.0) - 180.0) for x, y in zip(a0, a1))
        return pos, att  # type: ignore[return-value]
