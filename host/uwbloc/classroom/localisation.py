"""LocalisationServer (seed 4.1.3): one pose stream for the controller, from the source table 4.1
allows, with a fallback when that source goes silent.

Table 4.1 (teacher allows UWB x student selects UWB):

    teacher \\ student    ON      OFF
    ON                   UWB     mocap
    OFF                  mocap   mocap

Fallback: when the chosen source has delivered nothing for `stale_s`, the other one is used if it
is fresh and permitted (UWB needs the teacher's permission; motion capture is always permitted),
and every pose says so (`fallback`); with neither, the source is "none" and nothing is forwarded.
Each pose also carries its flying-area state, so the controller sees "outside" at once.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from .areas import Area, area_state
from .rotations import euler_deg
from .schema import MocapPose, StationPose

#: Motion capture silent for 20 frames at 100 Hz, or UWB for 16 polls at 15 ms: lost. Shorter
#: limits switch back and forth on a busy teacher whose frames arrive in bursts.
MOCAP_STALE_S = 0.2
UWB_STALE_S = 0.25


def table_4_1(uwb_allowed: bool, use_uwb: bool) -> str:
    """The localisation source of seed table 4.1."""
    return "uwb" if uwb_allowed and use_uwb else "mocap"


@dataclass(frozen=True)
class UwbPose:
    """A pose of the station's own host pipeline, in the classroom's terms (Unix time)."""
    t: float
    position: tuple[float, float, float]
    velocity: tuple[float, float, float] | None
    attitude_deg: tuple[float, float, float] | None
    status: str
    latency_s: float


@dataclass(frozen=True)
class SourceState:
    source: str          # mocap | uwb | none
    fallback: bool
    reason: str          # one line for the status and the dashboard


class LocalisationServer:
    def __init__(self, cf: str, forward: Callable[[StationPose], None], *, use_uwb: bool = False,
                 mocap_stale_s: float = MOCAP_STALE_S, uwb_stale_s: float = UWB_STALE_S,
                 clock: Callable[[], float] = time.monotonic, on_switch: Callable[[SourceState], None] | None = None
                 ) -> None:
        self.cf = cf
        self._forward = forward
        self._clock = clock
        self._lock = threading.Lock()
        self.uwb_allowed = False
        self.use_uwb = use_uwb
        self.area: Area | None = None
        self.mocap_stale_s, self.uwb_stale_s = mocap_stale_s, uwb_stale_s
        self._mocap_at: float | None = None
        self._uwb_at: float | None = None
        self._state = SourceState("none", False, "no localisation data yet")
        self._on_switch = on_switch
        self.seq = 0
        self.by_source = {"mocap": 0, "uwb": 0}
        self.fallback_poses = 0
        self.outside_poses = 0

    # --- settings (the teacher's permission, the student's selection, the area)
    def set_permission(self, uwb_allowed: bool) -> None:
        with self._lock:
            self.uwb_allowed = uwb_allowed
            self._decide(self._clock())

    def set_selection(self, use_uwb: bool) -> None:
        with self._lock:
            self.use_uwb = use_uwb
            self._decide(self._clock())

    def set_area(self, area: Area | None) -> None:
        with self._lock:
            self.area = area

    @property
    def state(self) -> SourceState:
        return self._state

    def mocap_age_s(self) -> float | None:
        at = self._mocap_at
        return None if at is None else self._clock() - at

    # --- inputs
    def on_mocap(self, m: MocapPose) -> None:
        with self._lock:
            self._mocap_at = now = self._clock()
            if self._decide(now).source == "mocap":
                self._emit(m.t, "mocap", m.position, None, euler_deg(m.quaternion), m.quaternion, "ok",
                           (time.time() - m.t) * 1e3)

    def on_uwb(self, p: UwbPose) -> None:
        with self._lock:
            self._uwb_at = now = self._clock()
            if self._decide(now).source == "uwb":
                self._emit(p.t, "uwb", p.position, p.velocity, p.attitude_deg, None, p.status, p.latency_s * 1e3)

    def tick(self) -> SourceState:
        """Re-decide without new data (a source that went silent is noticed here)."""
        with self._lock:
            return self._decide(self._clock())

    # --- internals
    def _fresh(self, at: float | None, stale_s: float, now: float) -> bool:
        return at is not None and now - at <= stale_s

    def _decide(self, now: float) -> SourceState:
        chosen = table_4_1(self.uwb_allowed, self.use_uwb)
        mocap_ok = self._fresh(self._mocap_at, self.mocap_stale_s, now)
        uwb_ok = self._fresh(self._uwb_at, self.uwb_stale_s, now)
        if chosen == "mocap":
            if mocap_ok:
                st = SourceState("mocap", False, "motion capture" + ("" if self.uwb_allowed or not self.use_uwb
                                                                      else " (UWB is not allowed by the teacher)"))
            elif self.uwb_allowed and uwb_ok:
                st = SourceState("uwb", True, "motion capture lost: flying on UWB")
            else:
                st = SourceState("none", False, "motion capture lost" + ("" if self.uwb_allowed else
                                                                         "; UWB not allowed: no position"))
        else:
            if uwb_ok:
                st = SourceState("uwb", False, "UWB")
            elif mocap_ok:
                st = SourceState("mocap", True, "no UWB pose: flying on motion capture")
            else:
                st = SourceState("none", False, "no UWB pose and no motion capture: no position")
        if st != self._state:
            self._state = st
            if self._on_switch is not None:
                self._on_switch(st)
        return st

    def _emit(self, t: float, source: str, position: tuple[float, float, float],
              velocity: tuple[float, float, float] | None, attitude: tuple[float, float, float] | None,
              quaternion: tuple[float, float, float, float] | None, status: str, latency_ms: float) -> None:
        where = area_state(self.area, position)
        pose = StationPose(cf=self.cf, seq=self.seq, t=t, sent=time.time(), source=source, position=position,
                           velocity=velocity, attitude_deg=attitude, quaternion=quaternion, status=status,
                           fallback=self._state.fallback, area=where, latency_ms=latency_ms)
        self.seq += 1
        self.by_source[source] += 1
        self.fallback_poses += pose.fallback
        self.outside_poses += where == "outside"
        self._forward(pose)
