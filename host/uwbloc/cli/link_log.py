"""Link trouble on stderr without a flood: one line per distinct problem, then counts.

cflib logs every failed connection and every packet its handlers choke on as an error with a
full traceback (a few hundred per minute for an unresolvable host, thousands for spoofed
datagrams). `LinkLog` takes over cflib's logger and the daemon's link events: the first time a
problem shows it prints one line, repeats are counted and summed up at most every `every_s`
seconds, and `counts` (the tally by problem) goes into the run's metrics.
"""
from __future__ import annotations

import logging
import re
import sys
import threading
import time
from typing import TextIO

#: Beyond this many distinct problems the rest are counted together.
MAX_PROBLEMS = 50
_NUMBER = re.compile(r"\d+(\.\d+)?")


def first_line(text: str) -> str:
    for line in str(text).splitlines():
        line = line.strip()
        if line and not line.startswith("Traceback"):
            return line
    return "unknown problem"


class LinkLog(logging.Handler):
    def __init__(self, stream: TextIO | None = None, quiet: bool = False, every_s: float = 10.0) -> None:
        super().__init__(level=logging.ERROR)
        self.stream = stream
        self.quiet = quiet
        self.every_s = every_s
        self._clock = time.monotonic
        self._lock_counts = threading.Lock()
        self._counts: dict[str, int] = {}      # problem -> occurrences
        self._unsaid: dict[str, int] = {}      # problem -> occurrences since it was last printed
        self._said_at: dict[str, float] = {}
        self._text: dict[str, str] = {}        # problem -> its words as first seen
        self._saved: list[tuple[logging.Logger, int, bool]] = []

    # --- wiring
    def install(self, *logger_names: str, silence: tuple[str, ...] = ()) -> LinkLog:
        """Route these loggers here, exclusively (no tracebacks through logging's last resort);
        `silence` loggers lose their warnings (what the caller reports itself, as link events)."""
        for name in logger_names + silence:
            lg = logging.getLogger(name)
            if any(lg is seen for seen, _, _ in self._saved):  # installed already (a link opened again)
                continue
            self._saved.append((lg, lg.level, lg.propagate))
            if name in silence:
                lg.setLevel(logging.ERROR)
                continue
            lg.addHandler(self)
            lg.setLevel(logging.ERROR)  # cflib's warnings repeat what the link events say
            lg.propagate = False
        return self

    def uninstall(self) -> None:
        for lg, level, propagate in self._saved:
            lg.removeHandler(self)
            lg.setLevel(level)
            lg.propagate = propagate
        self._saved.clear()

    # --- the problems
    def emit(self, record: logging.LogRecord) -> None:
        try:
            message = record.getMessage()
        except Exception:  # a malformed log call must not break the link thread that made it
            message = str(record.msg)
        self.problem(f"{record.name.split('.')[0]}: {first_line(message)}")

    def problem(self, line: str) -> None:
        key = _NUMBER.sub("#", line)
        with self._lock_counts:
            if key not in self._counts and len(self._counts) >= MAX_PROBLEMS:
                key = line = "other link problems"
            self._counts[key] = self._counts.get(key, 0) + 1
            self._text.setdefault(key, line)
            now = self._clock()
            first = self._counts[key] == 1
            due = not first and now - self._said_at.get(key, now) >= self.every_s
            if first or due:
                repeats = self._unsaid.pop(key, 0)
                self._said_at[key] = now
            else:
                self._unsaid[key] = self._unsaid.get(key, 0) + 1
                return
        if first:
            self._say(line)
        else:
            self._say(f"{line} ({repeats + 1} times in the last {self.every_s:.0f} s)")

    def _say(self, line: str) -> None:
        if self.quiet:
            return
        try:
            print(line, file=self.stream or sys.stderr, flush=True)
        except (OSError, ValueError):
            pass

    @property
    def counts(self) -> dict[str, int]:
        """Occurrences by problem, in the words of its first occurrence."""
        with self._lock_counts:
            return {self._text[k]: n for k, n in self._counts.items()}

    def repeats_line(self) -> str | None:
        """The problems that came more than once, for the end of a run."""
        many = [(k, n) for k, n in self.counts.items() if n > 1]
        if not many:
            return None
        return "link problems: " + "; ".join(f"{n} x {k}" for k, n in sorted(many, key=lambda kv: -kv[1]))
