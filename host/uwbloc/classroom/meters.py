"""Small counters the stations and the teacher share: a rate over the last second, and the
refusals (bus messages and HTTP requests dropped, by reason), logged without flooding the log."""
from __future__ import annotations

import logging
import threading
from collections import deque

#: A reason is logged for its first few refusals, then every LOG_EVERY-th.
LOG_FIRST = 5
LOG_EVERY = 100


class RateMeter:
    """Events per second over the last second (from the events' own monotonic times)."""

    def __init__(self, window_s: float = 1.0, maxlen: int = 512) -> None:
        self.window_s = window_s
        self._t: deque[float] = deque(maxlen=maxlen)

    def add(self, t: float) -> None:
        self._t.append(t)

    def hz(self, now: float) -> float:
        times = list(self._t)  # one C call: another thread may append while we look
        recent = [t for t in times if now - t <= self.window_s]
        if len(recent) < 3 or recent[-1] <= recent[0]:
            return 0.0
        return (len(recent) - 1) / (recent[-1] - recent[0])


class Refusals:
    """What was refused, by reason; each refusal is counted and (rate-limited) logged."""

    def __init__(self, log: logging.Logger) -> None:
        self._log = log
        self._lock = threading.Lock()
        self.by_reason: dict[str, int] = {}

    def add(self, reason: str, detail: str) -> None:
        with self._lock:
            n = self.by_reason.get(reason, 0) + 1
            self.by_reason[reason] = n
        if n <= LOG_FIRST or n % LOG_EVERY == 0:
            self._log.warning("refused (%s, #%d): %s", reason, n, detail)

    @property
    def total(self) -> int:
        with self._lock:
            return sum(self.by_reason.values())

    def to_dict(self) -> dict[str, int]:
        with self._lock:
            return dict(sorted(self.by_reason.items()))
