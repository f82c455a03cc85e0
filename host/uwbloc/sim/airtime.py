"""How busy the arena's air was: the share of time at least one frame is on it, per second and
over the run (frames that overlap count once: the air is one room).

`AirtimeMeter` sums the busy time as frames go on the air, in constant memory but one float per
simulated second (a flight can last a day): frames are held only until no later frame can
overlap them (a frame is never sent into the past). `airtime_use` is the same over a list."""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

_HELD = 64  # frames held before the ones no later frame can reach are summed


@dataclass(frozen=True)
class Airtime:
    per_second: tuple[float, ...]  # busy share of each whole second from 0 (a last partial one left out)
    overall: float                 # busy share of [0, t_end)
    frames: int

    def to_dict(self) -> dict[str, object]:
        return {"overall": self.overall, "peak": max(self.per_second, default=0.0),
                "per_second": list(self.per_second), "frames": self.frames}


class AirtimeMeter:
    """Frames (start, end) in seconds, summed into busy time per second of [0, until)."""

    def __init__(self, until: float = math.inf) -> None:
        self.until = until   # frames starting at or after it are left out (the flight's end)
        self.frames = 0
        self._held: list[tuple[float, float]] = []
        self._bins: list[float] = []
        self._busy = 0.0

    def add(self, start: float, end: float, now: float) -> None:
        """A frame on the air from start to end; `now`: no frame added later starts before it."""
        if start >= self.until:
            return
        self.frames += 1
        self._held.append((start, end))
        if len(self._held) > _HELD:
            self._sum(now)

    def _sum(self, before: float) -> None:
        """Merge the held frames into spans; sum the spans ending before `before`, keep the rest."""
        held = sorted(self._held)
        spans = [list(held[0])]
        for start, end in held[1:]:
            if start > spans[-1][1]:
                spans.append([start, end])
            else:
                spans[-1][1] = max(spans[-1][1], end)
        self._held = []
        for a, b in spans:
            if b < before:
                self._span(a, b)
            else:
                self._held.append((a, b))

    def _span(self, a: float, b: float) -> None:
        a, b = max(a, 0.0), min(b, self.until)
        if b <= a:
            return
        self._busy += b - a
        k = int(a)
        while a < b:  # a frame lasts microseconds: it spans two seconds at most
            if k >= len(self._bins):
                self._bins.extend([0.0] * (k + 1 - len(self._bins)))
            edge = min(b, k + 1.0)
            self._bins[k] += edge - a
            a, k = edge, k + 1

    def result(self, t_end: float | None = None) -> Airtime:
        """The busy shares over [0, t_end) (default: until); every frame added so far counted."""
        t_end = self.until if t_end is None else t_end
        if self._held:
            self._sum(math.inf)
        if not 0 < t_end < math.inf:
            return Airtime((), 0.0, self.frames)
        whole = int(t_end) if t_end >= 1.0 else 1  # a run under a second: its one partial second
        bins = self._bins + [0.0] * max(0, whole - len(self._bins))
        width = [min(1.0, t_end - k) for k in range(whole)]
        return Airtime(tuple(b / w for b, w in zip(bins, width)), self._busy / t_end, self.frames)


def airtime_use(frames: Iterable[tuple[float, float]], t_end: float) -> Airtime:
    """frames: (start, end) in seconds, in any order; those starting at t_end or later are left out."""
    if t_end <= 0:
        return Airtime((), 0.0, 0)
    meter = AirtimeMeter(until=t_end)
    for start, end in sorted(frames):
        meter.add(start, end, now=start)
    return meter.result()
