"""The host daemon's loop: poll -> localize -> judge anchors -> fuse attitude -> pose.

`HostPipeline` is the Python API a controller uses. The same object runs against every
transport (sim://, radio://, udp://, and the replay of a recording):

    pipeline = HostPipeline(transport, anchors, settings)
    pipeline.on_pose(cb)      # every Pose, as it is made
    pipeline.on_event(cb)     # every StatusEvent (an anchor dead, biased, failing, recovered)
    pipeline.on_batch(cb)     # every poll that brought distances: PollResult(batch, estimate, pose)
    for pose in pipeline.run(duration_s): ...    # or drive it with step()
    pipeline.stats            # PipelineStats: a snapshot of the counters so far
    pipeline.set_anchors(a)   # localize on other anchors from the next poll (any thread; link kept)

Callbacks run in the polling thread, in the order they were registered, before `run()` yields
the pose; they must be quick (a poll is due every 15 ms). The objects they receive are not
modified by the pipeline afterwards: they may be kept.
"""
from __future__ import annotations

import dataclasses
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.config import LocalizerConfig
from uwbloc.estimate.localizer import Localizer
from uwbloc.estimate.status import AnchorMonitor, StatusEvent
from uwbloc.estimate.types import PositionEstimate, RangeBatch
from uwbloc.link.transport import Transport
from uwbloc.recording import Recorder

from .attitude import Attitude, AttitudeSettings, correct
from .poller import Poller, PollSettings, Snapshot, reading_instants
from .pose import Pose
from .loop import PipelineLoop
from .stats import PipelineStats
from .yaw_setup import YawMeasurement, YawSetup

#: Status events kept for the metrics (the newest); a flapping anchor must not fill the memory.
MAX_EVENTS_KEPT = 1000


@dataclass(frozen=True)
class HostSettings:
    poll: PollSettings = field(default_factory=PollSettings)
    attitude: AttitudeSettings = field(default_factory=AttitudeSettings)
    localizer: LocalizerConfig = field(default_factory=LocalizerConfig)
    onboard_threshold_mm: int | None = None   # send the eq. 5.2 settings to the deck (None: keep)
    onboard_rho_permille: int | None = None
    slot_count: int | None = None   # TWR time slots of the room, sent to the deck (None: keep; 0: none)
    slot: int | None = None         # this Crazyflie's slot (None: the radio address's, modulo slot_count)


@dataclass(frozen=True)
class PollResult:
    """One poll that brought the distance table: what the localizer got and what it made."""
    batch: RangeBatch
    estimate: PositionEstimate | None
    pose: Pose | None


class HostPipeline(PipelineLoop[PollResult, Snapshot]):
    def __init__(self, transport: Transport, anchors: AnchorSet, settings: HostSettings = HostSettings(),
                 recorder: Recorder | None = None) -> None:
        self.transport = transport
        self.anchors = anchors
        self.settings = settings
        self.recorder = recorder
        self.poller = Poller(transport, settings.poll)
        super().__init__(self.poller)
        self.localizer = Localizer(settings.localizer, anchors)
        self.monitor = AnchorMonitor(anchors.ids, settings.localizer.monitor)
        self._events: deque[StatusEvent] = deque(maxlen=MAX_EVENTS_KEPT)  # the latest; all go to on_event
        self._event_callbacks: list[Callable[[StatusEvent], None]] = []
        self._attitude: Attitude | None = None
        self._attitude_settings = settings.attitude
        self._raw_yaw: float | None = None
        w = settings.attitude.yaw_setup_s
        self.yaw_setup: YawSetup | None = YawSetup(w) if w[1] > w[0] else None
        self.yaw_measurement: YawMeasurement | None = None
        self._started = False
        self._anchors_lock = threading.Lock()
        self._next_anchors: AnchorSet | None = None
        self._next_slots: tuple[int, int | None] | None = None
        self._earlier_corrections: dict[int, int] = {}  # eq. 5.2 counts of the localizers replaced

    # --- observers (on_pose, on_batch: PipelineLoop's)

    def on_event(self, callback: Callable[[StatusEvent], None]) -> None:
        """Call `callback(event)` for every anchor status event."""
        self._event_callbacks.append(callback)

    @property
    def events(self) -> tuple[StatusEvent, ...]:
        """The status events so far, oldest first: the latest MAX_EVENTS_KEPT of them (every one
        goes to the on_event callbacks and the recording)."""
        return tuple(self._events)

    @property
    def stats(self) -> PipelineStats:
        return self._tally.snapshot(self.poller.stats, self._restored, self._corrections())

    def _corrections(self) -> dict[int, int]:
        out = dict(self._earlier_corrections)
        for a, c in zip(self.anchors.ids, self.localizer.correction.counts.tolist()):
            out[a] = out.get(a, 0) + int(c)
        return out

    # --- the anchors

    def set_anchors(self, anchors: AnchorSet) -> None:
        """Localize on `anchors` from the next poll on (the room's anchors moved, were offset or
        mirrored): the next step() tells the deck the new ids when they differ and starts a fresh
        localizer and anchor monitor (what the old ones knew was of the old positions). The link
        stays open. Safe to call from any thread; the switch happens in the polling thread."""
        with self._anchors_lock:
            self._next_anchors = anchors

    def set_slots(self, slot_count: int, slot: int | None) -> None:
        """Range in TWR time slot `slot` of `slot_count` from the next poll on (None: the radio
        address's), as the classroom registry assigns it; thread-safe like set_anchors."""
        with self._anchors_lock:
            self._next_slots = (slot_count, slot)

    def _switch_anchors(self) -> None:
        with self._anchors_lock:
            anchors, self._next_anchors = self._next_anchors, None
            slots, self._next_slots = self._next_slots, None
        if slots is not None and slots != (self.settings.slot_count, self.settings.slot):
            self.settings = dataclasses.replace(self.settings, slot_count=slots[0], slot=slots[1])
            if self._started and anchors is None:
                self._configure()
        if anchors is None:
            return
        self._earlier_corrections = self._corrections()
        self.anchors = anchors
        self.localizer = Localizer(self.settings.localizer, anchors)
        self.monitor = AnchorMonitor(anchors.ids, self.settings.localizer.monitor)
        if self._started:
            self._configure()

    @property
    def started(self) -> bool:
        """The transport opened and the Crazyflie configured."""
        return self._started

    # --- running

    def start(self) -> None:
        if self._started:
            return
        self._switch_anchors()
        self.transport.open()
        self._configure()
        self._started = True

    def _configure(self) -> None:
        s = self.settings
        self.poller.configure(self.anchors.ids, s.onboard_threshold_mm, s.onboard_rho_permille, s.slot_count, s.slot)

    def close(self) -> None:
        self.poller.close()
        if self.recorder is not None:
            self.recorder.close()

    def step(self) -> Pose | None:
        """One poll and everything after it."""
        self._switch_anchors()
        polled = self._poll(self.poller)
        if polled is None:
            return None
        snap, t_ready, wall0 = polled
        batch = self._batch(snap)
        est = self.localizer.update(batch)
        for ev in self.monitor.update(batch, est):
            self._event(ev)
        if snap.attitude is not None:
            a = snap.attitude
            self._raw_yaw = a.yaw_deg
            self._attitude = correct(a.roll_deg, a.pitch_deg, a.yaw_deg, self._attitude_settings)
        processing = time.perf_counter() - wall0
        self._record_inputs(snap)
        if est is not None and self.yaw_setup is not None and not self.yaw_setup.done:
            self._measure_yaw(est.t, est.position)
        pose = None if est is None else self._pose(est, batch, snap, t_ready, processing)
        self._deliver(lambda: PollResult(batch, est, pose), pose, processing)
        return pose

    def _pose(self, est: PositionEstimate, batch: RangeBatch, snap: Snapshot, t_ready: float,
              processing: float) -> Pose:
        # From the newest reading to the end of the processing. The transport's clock may be
        # simulated (it stands still while the host computes), so the processing time is added
        # to the clock's reading from before it, never after (a wall clock would count it twice).
        fresh = batch.measured_t[batch.distances_m > 0]
        newest = float(fresh.max()) if fresh.size else snap.t_received
        att = self._attitude
        pose = Pose(t=est.t, position=est.position, velocity=est.velocity,
                    roll_deg=att.roll_deg if att else None, pitch_deg=att.pitch_deg if att else None,
                    yaw_deg=att.yaw_deg if att else None, status=est.status,
                    latency_s=t_ready - newest + processing, covariance=est.covariance)
        self._record_pose(pose)
        return pose

    def _measure_yaw(self, t: float, position: np.ndarray) -> None:
        assert self.yaw_setup is not None
        result = self.yaw_setup.add(t, position, self._raw_yaw)
        if result is None:
            return
        self.yaw_measurement = result
        if result.offset_deg is not None:
            self._attitude_settings = dataclasses.replace(self._attitude_settings, yaw_offset_deg=result.offset_deg)

    def _batch(self, snap: Snapshot) -> RangeBatch:
        measured = reading_instants(snap.t_reply_s, snap.ages_s, snap.rtt_s)
        return RangeBatch(t=snap.t_received, anchor_ids=snap.anchor_ids, distances_m=snap.distances_m,
                          flags=snap.flags, measured_t=measured,
                          onboard_correction=self.poller.onboard_threshold_mm > 0)

    def _event(self, ev: StatusEvent) -> None:
        self._events.append(ev)
        if self.recorder is not None:
            self.recorder.row("events.csv", (f"{ev.t * 1e3:.3f}", ev.anchor_id, ev.kind, ev.message))
        for cb in self._event_callbacks:
            cb(ev)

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
        if snap.attitude is not None and snap.t_attitude is not None and self._attitude is not None:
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
        c = pose.covariance
        cov = ((c[0, 0], c[1, 1], c[2, 2], c[0, 1], c[0, 2], c[1, 2]) if c is not None else (None,) * 6)
        rec.row("poses.csv", (t_ms, _f(p[0]), _f(p[1]), _f(p[2]), _f(v[0]), _f(v[1]), _f(v[2]),
                              _f(pose.roll_deg), _f(pose.pitch_deg), _f(pose.yaw_deg), pose.status,
                              f"{pose.latency_s * 1e3:.3f}", *(_g(x) for x in cov)))


def _f(x: float | None) -> str:
    return "" if x is None or x != x else f"{x:.5f}"


def _g(x: float | None) -> str:
    """A variance: m^2 from below a square millimetre up, four significant digits."""
    return "" if x is None or x != x else f"{x:.4g}"
