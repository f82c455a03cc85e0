"""A DW1000's free-running system time: a 40-bit counter of 15.65 ps ticks (63.8976 GHz),
started at a random offset and running fast or slow by its crystal's error in ppm."""
from __future__ import annotations

from dataclasses import dataclass

from uwbloc.protocol import TICK_HZ, TIMESTAMP_BITS

WRAP = 1 << TIMESTAMP_BITS


@dataclass(frozen=True)
class DeviceClock:
    offset_ticks: int
    drift_ppm: float

    def ticks(self, t: float) -> int:
        """Counter value at true time t (s). Float seconds resolve 1e-15 s at t = 60 s, well
        below one tick (1.565e-11 s)."""
        return int(self.offset_ticks + t * TICK_HZ * (1.0 + self.drift_ppm * 1e-6)) % WRAP
