"""Constant memory for runs of any length (a daemon runs for a whole lesson).

`Decimated` is a list that keeps at most `capacity` items evenly spread over everything
appended: when full it drops every other item and from then on keeps one in twice as many. Its
percentiles and spreads estimate those of the whole stream from >= capacity / 2 samples evenly
spread in time, without a random generator (runs stay reproducible). `resident_mb` is the
process's resident memory, for the runs that report it; `release_free_memory` returns the C
heap's free pages to the system, which a daemon does once a minute.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
from typing import Any, TypeVar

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


def release_free_memory() -> bool:
    """Hand the C allocator's free pages back to the system (glibc's malloc_trim). A daemon's
    numpy temporaries of varying sizes leave freed memory scattered in the heap, which glibc keeps:
    without this the resident size creeps up by megabytes an hour with no object alive. False
    where the C library has no malloc_trim (it then does nothing)."""
    trim = _malloc_trim()
    return bool(trim(0)) if trim is not None else False


@functools.lru_cache(maxsize=1)
def _malloc_trim() -> Any:
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None


def resident_mb() -> float | None:
    """Resident memory of this process in MB (Linux /proc), None where it cannot be read."""
    try:
        with open("/proc/self/statm", "rb") as f:
            pages = int(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6

