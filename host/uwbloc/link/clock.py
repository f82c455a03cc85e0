"""Clocks a transport can live in: the wall clock for real links (monotonic, so schedules do not
jump with NTP), and a stepped clock for links that play recorded data (time moves only when the
poller sleeps)."""
from __future__ import annotations

import time


class MonotonicClock:
    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, t: float) -> None:
        delay = t - time.monotonic()
        if delay > 0:
            time.sleep(delay)


class SteppedClock:
    """Time that passes only by sleeping: a replayed link answers at once, at recorded times."""

    def __init__(self, t0: float = 0.0) -> None:
        self.t = t0

    def now(self) -> float:
        return self.t

    def sleep_until(self, t: float) -> None:
        self.t = max(self.t, t)
