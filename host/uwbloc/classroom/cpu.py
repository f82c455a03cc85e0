"""CPU time of a process or of one of its threads, from Linux's /proc (None elsewhere)."""
from __future__ import annotations

import os


def _ticks(path: str) -> float | None:
    try:
        with open(path) as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    # after the command name: state is field 3; utime and stime are fields 14 and 15
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def process_cpu_s(pid: int) -> float | None:
    return _ticks(f"/proc/{pid}/stat")


def thread_cpu_s(native_id: int) -> float | None:
    """A thread of this process (threading.get_native_id() inside it)."""
    return _ticks(f"/proc/self/task/{native_id}/stat")
