"""Progress lines for long work, on stderr: one line rewritten in a terminal, a line every few
seconds when stderr is a file or a pipe; and the line a pipeline's status event prints."""
from __future__ import annotations

import sys
import time

from uwbloc.estimate.status import StatusEvent


def print_event(ev: StatusEvent, t0: float = 0.0) -> None:
    """An anchor status event on stderr, timed from t0 (the run's start on its link clock)."""
    print(f"t={ev.t - t0:7.2f} s  {ev.message}", file=sys.stderr)


class Progress:
    def __init__(self, label: str, total: float, unit: str = "s", enabled: bool = True) -> None:
        self.label, self.total, self.unit = label, total, unit
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self._wall0 = time.monotonic()
        self._last = self._wall0
        self._every = 0.2 if self.tty else 5.0

    def update(self, done: float, extra: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < self._every:
            return
        self._last = now
        pct = 100.0 * done / self.total if self.total else 100.0
        line = f"{self.label}: {done:6.1f}/{self.total:.1f} {self.unit} ({pct:3.0f}%) {extra}"
        if self.tty:
            sys.stderr.write("\r" + line.ljust(78))
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()

    def done(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\r" + " " * 78 + "\r")
            sys.stderr.flush()

    @property
    def elapsed(self) -> float:
        return time.monotonic() - self._wall0
