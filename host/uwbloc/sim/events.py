"""A discrete-event loop in simulated seconds: deterministic (ties run in scheduling order)."""
from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable
from typing import Any


class EventLoop:
    def __init__(self) -> None:
        self.now = 0.0
        self._queue: list[tuple[float, int, Callable[..., None], Any]] = []
        self._order = itertools.count()
        self.processed = 0

    def at(self, t: float, fn: Callable[..., None], arg: Any = None) -> None:
        """Run fn(arg) at time t (never in the past)."""
        heapq.heappush(self._queue, (t if t > self.now else self.now, next(self._order), fn, arg))

    def run_until(self, t_end: float, stop: Callable[[], bool] | None = None) -> bool:
        """Process events up to t_end. With `stop`, return True as soon as it holds after an
        event (now = that event's time); otherwise advance now to t_end and return False."""
        queue = self._queue
        pop = heapq.heappop
        while queue and queue[0][0] <= t_end:
            t, _, fn, arg = pop(queue)
            self.now = t
            fn(arg)
            self.processed += 1
            if stop is not None and stop():
                return True
        if t_end > self.now:
            self.now = t_end
        return False
