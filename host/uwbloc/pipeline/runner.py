"""The host daemon's loop: poll -> localize -> judge anchors -> fuse attitude -> pose.

`HostPipeline` is the Python API a controller uses: iterate `run()` for poses, or register a
callback with `on_pose`. The same object runs against every transport (sim://, radio://,
udp://, and the replay of a recording).
"""
from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.bounded import Decimated
from uwbloc.estimate.config import LocalizerConfig
from uwbloc.estimate.localizer import Localizer
from uwbloc.estimate.status import AnchorMonitor, StatusEvent
from uwbloc.estimate.types import RangeBatch
from uwbloc.link.transport import Transport
from uwbloc.recording import Recorder

from .attitude import Attitude, AttitudeSettings, correct
from .poller import Poller, PollSettings, Snapshot
from .pose import Pose

#: Status events kept for the metrics (the newest); a flapping anchor must not fill the memory.
MAX_EVENTS_KEPT = 1000
# Age readings arrive in whole milliseconds (truncated): on average half a millisecond more.
_AGE_ROUNDING_S = 0.0005


@dataclass(frozen=True)
class HostSettings:
    poll: PollSettings = field(default_factory=PollSettings)
    attitude: AttitudeSettings = field(default_factory=AttitudeSettings)
    localizer: LocalizerConfig = field(default_factory=LocalizerConfig)
    onboard_threshold_mm: int | None = None   # send the eq. 5.2 settings to the deck (None: keep)
    onboard_rho_permille: int | None = None


@dataclass
class RunStats:
    poses: int = 0
    ok_poses: int = 0
    # Samples for the percentiles, bounded: a daemon runs for hours (uwbloc.bounded).
    latency_s: list[float] = field(default_factory=Decimated)
    processing_s: list[float] = field(default_factory=Decimated)
    t_first: float | None = None
    t_last: float | None = None

    @property
    def update_rate_hz(self) -> float:
        if self.t_first is None or self.t_last is None or self.t_last <= self.t_first:
            return 0.0
        return (self.poses - 1) / (self.t_last - self.t_first)


class HostPipeline:
    def __init__(self, transport: Transport, anchors: AnchorSet, settings: HostSettings = HostSettings(),
                 recorder: Recorder | None = None,
                 on_event: Callable[[StatusEvent], None] | None = None) -> None:
        self.transport = transport
        self.anchors = anchors
        self.settings = settings
        self.recorder = recorder
        self.poller = Poller(transport, settings.poll)
        self.localizer = Localizer(settings.localizer, anchors)
        self.monitor = AnchorMonitor(anchors.ids, settings.localizer.monitor)
        self.stats = RunStats()
        self.events: deque[StatusEvent] = deque(maxlen=MAX_EVENTS_KEPT)  # the latest; all go to callbacks
        self._on_event = on_event
        self._callbacks: list[Callable[[Pose], None]] = []
        self._attitude: Attitude | None = None
        self._started = False
        self._restored = 0

    @property
    def started(self) -> bool:
        """The transport opened and the Crazyflie configured."""
        return self._started

    def on_pose(self, callback: Callable[[Pose], None]) -> None:
        self._callbacks.append(callback)

    def start(self) -> None:
        if self._started:
            return
        self.transport.open()
        s = self.settings
        self.poller.configure(self.anchors.ids, s.onboard_threshold_mm, s.onboard_rho_permille)
        self._started = True

    def close(self) -> None:
        self.poller.close()
        if self.recorder is not None:
            self.recorder.close()

    def run(self, duration_s: float | None = None, should_stop: Callable[[], bool] | None = None) -> Iterator[Pose]:
        """Poll until duration_s of the transport's clock has passed (forever when None)."""
        self.start()
        clock = self.poller.clock
        t_end = None if duration_s is None else clock.now() + duration_s
        while (t_end is None or clock.now() < t_end) and not (should_stop is not None and should_stop()):
            self.poller.wait_next()
            pose = self.step()
            if pose is not None:
                yield pose

    def step(self) -> Pose | None:
        """One poll and everything after it."""
        restored = getattr(getattr(self.transport, "stats", None), "restored", 0)
        if restored != self._restored:  # a new connection may be a rebooted deck: configure it again
            self._restored = restored
            s = self.settings
            self.poller.configure(self.anchors.ids, s.onboard_threshold_mm, s.onboard_rho_permille)
        snap = self.poller.poll()
        if snap is None:
            return None
        wall0 = time.perf_counter()
        batch = self._batch(snap)
        est = self.localizer.update(batch)
        for ev in self.monitor.update(batch, est):
            self._event(ev)
        if snap.attitude is not None:
            a = snap.attitude
            self._attitude = correct(a.roll_deg, a.pitch_deg, a.yaw_deg, self.settings.attitude)
        processing = time.perf_counter() - wall0
        self._record_inputs(snap)
        if est is None:
            return None
        now = self.poller.clock.now()
        fresh = batch.measured_t[batch.distances_m > 0]
        newest = float(fresh.max()) if fresh.size else snap.t_received
        att = self._attitude
        pose = Pose(t=est.t, position=est.position, velocity=est.velocity,
                    roll_deg=att.roll_deg if att else None, pitch_deg=att.pitch_deg if att else None,
                    yaw_deg=att.yaw_deg if att else None, status=est.status,
                    latency_s=now - newest + processing)
        st = self.stats
        st.poses += 1
        st.ok_poses += pose.ok
        st.t_first = pose.t if st.t_first is None else st.t_first
        st.t_last = pose.t
        st.latency_s.append(pose.latency_s)
        st.processing_s.append(processing)
        self._record_pose(pose)
        for cb in self._callbacks:
            cb(pose)
        return pose

    def _batch(self, snap: Snapshot) -> RangeBatch:
        # Each reading's instant: the reply's arrival minus its age, the rounding of the age
        # and the downlink half of the round trip.
        measured = snap.t_received - snap.ages_s - _AGE_ROUNDING_S - snap.rtt_s / 2
        return RangeBatch(t=snap.t_received, anchor_ids=snap.anchor_ids, distances_m=snap.distances_m,
                          flags=snap.flags, measured_t=measured,
                          onboard_correction=self.poller.onboard_threshold_mm > 0)

    def _event(self, ev: StatusEvent) -> None:
        self.events.append(ev)
        if self.recorder is not None:
            self.recorder.row("events.csv", (f"{ev.t * 1e3:.3f}", ev.anchor_id, ev.kind, ev.message))
        if self._on_event is not None:
            self._on_event(ev)

    def _record_inputs(self, snap: Snapshot) -> None:
        rec = self.recorder
        if rec is None:
            return
        t_ms = f"{snap.t_received * 1e3:.3f}"
        rec.rows("distances.csv", [(t_ms, int(a), f"{d:.3f}", int(f), int(round(g * 1e3)))
                                   for a, d, f, g in zip(snap.anchor_ids, snap.distances_m, snap.flags, snap.ages_s)])
        tr = self.localizer.trace
        if tr is not None:
            rec.rows("filtered.csv", [(t_ms, int(a), _f(r), _f(c), _f(f))
                                      for a, r, c, f in zip(tr.anchor_ids, tr.raw_m, tr.corrected_m, tr.filtered_m)])
        if snap.attitude is not None and self._attitude is not None:
            a, c = snap.attitude, self._attitude
            rec.row("attitude.csv", (f"{snap.t_attitude * 1e3:.3f}", _f(a.roll_deg), _f(a.pitch_deg), _f(a.yaw_deg),
                                     _f(c.roll_deg), _f(c.pitch_deg), _f(c.yaw_deg)))

    def _record_pose(self, pose: Pose) -> None:
        rec = self.recorder
        if rec is None:
            return
        t_ms = f"{pose.t * 1e3:.3f}"
        p = pose.position
        rec.row("estimates.csv", (t_ms, _f(p[0]), _f(p[1]), _f(p[2])))
        v = pose.velocity if pose.velocity is not None else (np.nan,) * 3
        rec.row("poses.csv", (t_ms, _f(p[0]), _f(p[1]), _f(p[2]), _f(v[0]), _f(v[1]), _f(v[2]),
                              _f(pose.roll_deg), _f(pose.pitch_deg), _f(pose.yaw_deg), pose.status,
                              f"{pose.latency_s * 1e3:.3f}"))


def _f(x: float | None) -> str:
    return "" if x is None or x != x else f"{x:.5f}"
