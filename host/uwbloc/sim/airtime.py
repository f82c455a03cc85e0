"""How busy the arena's air was: the share of time at least one frame is on it, per second and
over the run (frames that overlap count once: the air is one room)."""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Airtime:
    per_second: tuple[float, ...]  # busy share of each whole second from 0 (a last partial one left out)
    overall: float                 # busy share of [0, t_end)
    frames: int

    def to_dict(self) -> dict[str, object]:
        return {"overall": self.overall, "peak": max(self.per_second, default=0.0),
                "per_second": list(self.per_second), "frames": self.frames}


def airtime_use(frames: Iterable[tuple[float, float]], t_end: float) -> Airtime:
    """frames: (start, end) in seconds, in any order; those starting at t_end or later are left out."""
    if t_end <= 0:
        return Airtime((), 0.0, 0)
    spans = sorted(f for f in frames if f[0] < t_end)
    bins = [0.0] * math.ceil(t_end)
    busy = 0.0
    run_start = run_end = -1.0

    def add(a: float, b: float) -> None:
        nonlocal busy
        a, b = max(a, 0.0), min(b, t_end)
        if b <= a:
            return
        busy += b - a
        k = int(a)
        while a < b:  # a frame lasts microseconds: it spans two seconds at most
            edge = min(b, k + 1.0)
            bins[k] += edge - a
            a, k = edge, k + 1

    for start, end in spans:  # merge overlapping frames, then count each merged span once
        if start > run_end:
            add(run_start, run_end)
            run_start, run_end = start, end
        else:
            run_end = max(run_end, end)
    add(run_start, run_end)
    whole = int(t_end) if t_end >= 1.0 else len(bins)  # a run under a second: its one partial second
    width = [min(1.0, t_end - k) for k in range(whole)]
    return Airtime(tuple(b / w for b, w in zip(bins, width)), busy / t_end, len(spans))
