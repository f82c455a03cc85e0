"""The TeacherService's live picture of the room (seed 4.1.4): every station's latest pose, its
source, rate and latency, its presence, its status, and each anchor's health as the stations
report it. Poses arrive asynchronously, each timestamped and tagged with its source.

A measurement window (`start_window`, `end_window`) keeps every latency sample and the range of
sequence numbers each station delivered, for the benchmark's loss and latency figures.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from uwbloc.bounded import Decimated

from .meters import RateMeter
from .schema import AnchorEvent, MocapPose, StationPose, StationStatus

#: Latency samples kept per station for the dashboard's figures.
RECENT = 256
#: The dashboard's rate and latency figures are recomputed this often (the positions every push).
FIGURES_EVERY_S = 0.25


@dataclass
class WindowCounts:
    received: int = 0
    first_seq: int | None = None
    last_seq: int | None = None
    out_of_order: int = 0
    latency_ms: list[float] = field(default_factory=Decimated)  # a window may last a whole lesson

    @property
    def expected(self) -> int:
        return 0 if self.first_seq is None or self.last_seq is None else self.last_seq - self.first_seq + 1

    @property
    def lost(self) -> int:
        return max(0, self.expected - self.received)


@dataclass
class StationView:
    cf: str
    connected: bool = False
    presence_changed: float | None = None   # monotonic time of the last arrival or departure
    pose: StationPose | None = None
    pose_received: float | None = None     # monotonic
    status: StationStatus | None = None
    mocap: MocapPose | None = None
    received: int = 0
    last_seq: int | None = None
    rate: RateMeter = field(default_factory=RateMeter)
    latency_ms: deque[float] = field(default_factory=lambda: deque(maxlen=RECENT))
    window: WindowCounts | None = None
    figures: tuple[float, float, float | None, float | None] = (-1.0, 0.0, None, None)  # at, rate, p50, p99


class Room:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.stations: dict[str, StationView] = {}
        self.anchor_reports: dict[int, dict[str, set[str]]] = {}   # anchor -> station -> conditions
        self.events: deque[tuple[float, str, str]] = deque(maxlen=100)  # (unix, cf, message)
        self._window_open = False

    def _view(self, cf: str) -> StationView:
        v = self.stations.get(cf)
        if v is None:
            v = self.stations[cf] = StationView(cf)
            if self._window_open:
                v.window = WindowCounts()
        return v

    def ensure(self, cf: str) -> None:
        with self._lock:
            self._view(cf)

    # --- inputs
    def on_presence(self, cf: str, alive: bool) -> None:
        with self._lock:
            v = self._view(cf)
            if v.connected != alive:
                v.connected = alive
                v.presence_changed = time.monotonic()
                self.events.append((time.time(), cf, "connected" if alive else "gone"))
            if not alive:  # what a vanished station reported stops counting for its anchors
                for reports in self.anchor_reports.values():
                    reports.pop(cf, None)

    def on_pose(self, pose: StationPose, received_unix: float) -> None:
        now = time.monotonic()
        latency = (received_unix - pose.sent) * 1e3
        with self._lock:
            v = self._view(pose.cf)
            v.pose, v.pose_received = pose, now
            v.received += 1
            v.rate.add(now)
            v.latency_ms.append(latency)
            w = v.window
            if w is not None:
                w.received += 1
                w.latency_ms.append(latency)
                if w.first_seq is None:
                    w.first_seq = pose.seq
                if w.last_seq is not None and pose.seq <= w.last_seq:
                    w.out_of_order += 1
                else:
                    w.last_seq = pose.seq
            v.last_seq = pose.seq

    def on_status(self, st: StationStatus) -> None:
        with self._lock:
            self._view(st.cf).status = st

    def on_event(self, ev: AnchorEvent) -> None:
        with self._lock:
            self._view(ev.cf)
            reports = self.anchor_reports.setdefault(ev.anchor, {})
            active = reports.setdefault(ev.cf, set())
            if ev.event == "recovered":
                active.clear()  # the station names the condition in the message; any recovery clears it here
            else:
                active.add(ev.event)
            self.events.append((time.time(), ev.cf, ev.message))

    def on_mocap(self, m: MocapPose) -> None:
        with self._lock:
            self._view(m.cf).mocap = m

    # --- measurement windows
    def start_window(self) -> None:
        with self._lock:
            self._window_open = True
            for v in self.stations.values():
                v.window = WindowCounts()

    def end_window(self) -> dict[str, WindowCounts]:
        with self._lock:
            self._window_open = False
            out = {cf: v.window for cf, v in self.stations.items() if v.window is not None}
            for v in self.stations.values():
                v.window = None
        return out

    # --- output
    def snapshot(self, areas: dict[str, Any], students: dict[str, str]) -> dict[str, Any]:
        now = time.monotonic()
        out: dict[str, Any] = {}
        with self._lock:
            for cf, v in sorted(self.stations.items()):
                out[cf] = self._station_json(v, now, areas.get(cf), students.get(cf, ""))
            health = {str(a): {"state": _health(reports), "reports": {cf: sorted(c) for cf, c in reports.items() if c}}
                      for a, reports in sorted(self.anchor_reports.items())}
            events = [{"t": t, "cf": cf, "message": m} for t, cf, m in list(self.events)[-20:]]
        return {"students": out, "anchor_health": health, "events": events}

    @staticmethod
    def _station_json(v: StationView, now: float, area: Any, student: str) -> dict[str, Any]:
        p, st = v.pose, v.status
        if now - v.figures[0] >= FIGURES_EVERY_S:
            lat = sorted(v.latency_ms)
            v.figures = (now, round(v.rate.hz(now), 1), _quantile(lat, 0.5), _quantile(lat, 0.99))
        _, rate, p50, p99 = v.figures
        fresh = v.pose_received is not None and now - v.pose_received < 0.5
        source = st.source if st is not None else (p.source if p is not None else "none")
        if not v.connected:
            status = "gone"
        elif st is not None and st.source == "none":
            status = "no position"
        elif p is not None and fresh and p.area == "outside":
            status = "outside its area"
        elif st is not None and st.fallback:
            status = "fallback"
        elif not fresh:
            status = "no poses"
        else:
            status = "ok"
        return {
            "connected": v.connected,
            "student": student,
            "source": source,
            "fallback": bool(st.fallback) if st is not None else False,
            "use_uwb": bool(st.use_uwb) if st is not None else False,
            "pose_rate_hz": rate,
            "latency_ms": p50,
            "latency_p99_ms": p99,
            "area": area,
            "area_state": p.area if p is not None else "none",
            "status": status,
            "message": st.message if st is not None else "",
            "position": list(p.position) if p is not None else None,
            "pose_source": p.source if p is not None else None,
            "pose_age_ms": round((now - v.pose_received) * 1e3, 1) if v.pose_received is not None else None,
            "attitude_deg": list(p.attitude_deg) if p is not None and p.attitude_deg is not None else None,
            "mocap": list(v.mocap.position) if v.mocap is not None else None,
            "link": st.link if st is not None else "waiting",
            "uwb_revision": st.uwb_revision if st is not None else -1,
            "received": v.received,
            "published": st.published if st is not None else None,
            "refused": st.refused if st is not None else 0,
            "anchors": {str(a): c for a, c in st.anchors.items()} if st is not None else {},
            # the TWR time slot its deck reports ranging in ("3/4"; "" without slots)
            "deck_slot": f"{st.slot}/{st.slots}" if st is not None and st.slots else "",
        }


def _quantile(ordered: list[float], q: float) -> float | None:
    if not ordered:
        return None
    return round(ordered[min(len(ordered) - 1, int(q * len(ordered)))], 2)


def _health(reports: dict[str, set[str]]) -> str:
    conditions = sorted({c for cs in reports.values() for c in cs})
    return ", ".join(conditions) if conditions else "ok"
