"""The faults of a course, each caused and timed in a running SimClassroom (the tests assert on
these figures, the benchmark reports them). Times are seconds on the teacher's monotonic clock
from the fault to what the teacher's picture of the room shows."""
from __future__ import annotations

import signal
import time
from typing import Any

from .session import SimClassroom

POLL_S = 0.005


def _first_times(room: SimClassroom, done: Any, names: list[str], timeout_s: float,
                 t0: float | None = None) -> dict[str, float | None]:
    """For each station, the seconds from t0 (default: now) until done(station_state) first held
    (None: not within timeout_s)."""
    t0 = time.monotonic() if t0 is None else t0
    out: dict[str, float | None] = {n: None for n in names}
    while time.monotonic() - t0 < timeout_s and any(v is None for v in out.values()):
        students = room.snapshot()["students"]
        now = time.monotonic() - t0
        for n in names:
            if out[n] is None and n in students and done(students[n]):
                out[n] = now
        time.sleep(POLL_S)
    return out


def _worst(times: list[float | None]) -> float | None:
    """The longest of the times, None if any never happened."""
    if any(t is None for t in times):
        return None
    return max((t for t in times if t is not None), default=0.0)


def _flying(s: dict[str, Any]) -> bool:
    """Present, and its latest pose is fresh."""
    return bool(s["connected"]) and s["pose_age_ms"] is not None and s["pose_age_ms"] < 100


def anchor_change(room: SimClassroom, dz: float = 0.01, timeout_s: float = 5.0) -> dict[str, Any]:
    """Shift the anchors by dz (then back): how long until every present station runs on them."""
    assert room.teacher is not None
    names = [n for n, s in room.snapshot()["students"].items() if s["connected"]]
    results = []
    for step in (dz, -dz):
        rev = room.teacher.apply_offset((0.0, 0.0, step)).revision
        results.append(_first_times(room, lambda s, rev=rev: s["uwb_revision"] == rev, names, timeout_s))
    return {"per_station_s": results, "max_s": _worst([v for r in results for v in r.values()])}


def mocap_dropout(room: SimClassroom, cf: str, seconds: float = 1.5, timeout_s: float = 5.0) -> dict[str, Any]:
    """Occlude one Crazyflie from the cameras: how long until its station flies on UWB (or says it
    has no position), what it says, and how long until it is back on motion capture."""
    assert room.mocap is not None
    allowed = room.snapshot()["uwb_allowed"]
    room.mocap.hide(cf, seconds)
    expected = "uwb" if allowed else "none"
    switched = _first_times(room, lambda s: s["source"] == expected, [cf], timeout_s)[cf]
    message = room.snapshot()["students"][cf]["message"]
    fallback = room.snapshot()["students"][cf]["fallback"]
    back = _first_times(room, lambda s: s["source"] == "mocap" and not s["fallback"], [cf], seconds + timeout_s)[cf]
    return {"uwb_allowed": allowed, "switched_after_s": switched, "source": expected, "fallback_flag": fallback,
            "message": message, "back_on_mocap_after_s": back, "occluded_s": seconds}


def vanish(room: SimClassroom, cf: str, how: str, timeout_s: float = 5.0) -> dict[str, Any]:
    """`kill`: the station's process dies (its connection closes). `freeze`: it stops dead, as a
    hung computer or a pulled cable (the link's lease runs out), then resumes."""
    proc = room.stations[cf].process
    t0 = time.monotonic()
    proc.send_signal(signal.SIGKILL if how == "kill" else signal.SIGSTOP)
    out: dict[str, Any] = {"how": how,
                           "gone_after_s": _first_times(room, lambda s: not s["connected"], [cf], timeout_s, t0)[cf]}
    if how == "freeze":
        proc.send_signal(signal.SIGCONT)
        out["back_after_s"] = _first_times(room, _flying, [cf], 20.0)[cf]
    return out


def teacher_restart(room: SimClassroom, away_s: float = 2.0, timeout_s: float = 20.0) -> dict[str, Any]:
    """Stop the teacher (bus, motion capture, dashboard) for away_s, start it again on the same
    endpoints and files: do the stations fly on, and how soon are they all back?"""
    assert room.teacher is not None
    names = [n for n, s in room.snapshot()["students"].items() if s["connected"]]
    seq_before = {n: room.teacher.room.stations[n].last_seq for n in names}
    revision = room.teacher.manager.state.revision
    room.stop_teacher()
    time.sleep(away_s)
    t0 = time.monotonic()
    room.start_teacher()
    started = time.monotonic() - t0
    back = _first_times(room, _flying, names, timeout_s, t0)  # from the moment the teacher starts again
    assert room.teacher is not None
    seq_after = {n: room.teacher.room.stations[n].last_seq for n in names}
    flown: dict[str, int | None] = {}
    for n in names:
        a, b = seq_before[n], seq_after[n]
        flown[n] = b - a if a is not None and b is not None else None
    return {"away_s": away_s, "revision_kept": room.teacher.manager.state.revision == revision,
            "back_after_s": back, "all_back_after_s": _worst(list(back.values())),
            "teacher_started_s": round(started, 3), "poses_while_away_and_back": flown}
