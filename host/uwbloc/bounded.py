"""Constant memory for runs of any length (a daemon runs for a whole lesson).

`Decimated` is a list that keeps at most `capacity` items evenly spread over everything
appended: when full it drops every other item and from then on keeps one in twice as many. Its
percentiles and spreads estimate those of the whole stream from >= capacity / 2 samples evenly
spread in time, without a random generator (runs stay reproducible). `resident_mb` is the
process's resident memory, for the runs that report it.
"""
from __future__ import annotations

import os
from typing import TypeVar

T = TypeVar("T")

#: Samples kept per statistic: a percentile from >= 1024 evenly spread samples is within a
#: fraction of a percent of the whole run's.
DEFAULT_CAPACITY = 2048


class Decimated(list[T]):
    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        super().__init__()
        if capacity < 2 or capacity % 2:
            raise ValueError("capacity must be an even number >= 2")
        self.capacity = capacity
        self.stride = 1   # one item kept per `stride` appended
        self.seen = 0     # items appended in all

    def append(self, item: T) -> None:
        k = self.seen
        self.seen += 1
        if k % self.stride:
            return
        super().append(item)
        if len(self) >= self.capacity:
            del self[1::2]
            self.stride *= 2

    @property
    def complete(self) -> bool:
        """Every item appended is still here."""
        return self.seen == len(self)


def resident_mb() -> float | None:
    """Resident memory of this process in MB (Linux /proc), None where it cannot be read."""
    try:
        with open("/proc/self/statm", "rb") as f:
            pages = int(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6

