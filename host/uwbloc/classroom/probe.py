"""Watch the dashboard's WebSocket as a page does and count its updates (the benchmark runs this
in a process of its own, so its CPU is not the teacher's):

    python -m uwbloc.classroom.probe ws://127.0.0.1:8080/ws SECONDS   -> one JSON line
"""
from __future__ import annotations

import json
import signal
import sys
import time
from typing import Any


def watch(url: str, seconds: float) -> dict[str, Any]:
    from websockets.sync.client import connect

    stamps: list[float] = []
    changed = 0
    students: list[int] = []
    last_t = None
    with connect(url, open_timeout=5.0, max_size=2 ** 22) as ws:
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            try:
                text = ws.recv(timeout=max(0.01, t_end - time.monotonic()))
            except (TimeoutError, KeyboardInterrupt):
                break
            stamps.append(time.monotonic())
            state = json.loads(text)
            if state.get("t") != last_t:
                changed += 1
                last_t = state.get("t")
            students.append(sum(1 for s in state.get("students", {}).values() if s.get("connected")))
    span = stamps[-1] - stamps[0] if len(stamps) > 1 else 0.0
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    return {"messages": len(stamps), "updates": changed, "span_s": round(span, 3),
            "updates_per_s": round((changed - 1) / span, 2) if span > 0 else 0.0,
            "max_gap_ms": round(max(gaps) * 1e3, 1) if gaps else None,
            "min_connected": min(students) if students else 0}


def _stop(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, _stop)  # stopped early: report what was seen so far
    print(json.dumps(watch(sys.argv[1], float(sys.argv[2]))))
