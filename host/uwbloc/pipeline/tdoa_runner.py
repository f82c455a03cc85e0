"""The TDoA host loop: poll the tag's TDoA table -> TDoA localizer -> pose (docs/tdoa.md).

The range pipeline's counterpart for a listening tag, on any transport: a Crazyflie whose deck
it switches to TDoA (`uwbloc run --mode tdoa`), or a recorded TDoA log (replay --tdoa, whose
table is served as it is: configure=False). The attitude and the anchor monitor of the range
pipeline are not part of it yet, so it has no status events. Its API is HostPipeline's where the
two share a meaning:

    pipeline = TdoaPipeline(transport, anchors, settings, start)
    pipeline.on_pose(cb)      # every Pose, as it is made
    pipeline.on_batch(cb)     # every poll that brought the table: TdoaPollResult(batch, estimate, pose)
    for pose in pipeline.run(duration_s): ...    # or drive it with step()
    pipeline.stats            # PipelineStats: a snapshot of the counters so far
"""
from __future__ import annotations

import time
from dataclasses import dataclass

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.status import StatusEvent
from uwbloc.estimate.tdoa import TdoaBatch
from uwbloc.estimate.tdoa_localizer import TdoaLocalizer
from uwbloc.estimate.types import PositionEstimate
from uwbloc.link.transport import Transport

from .loop import PipelineLoop
from .poller import reading_instants
from .pose import Pose
from .runner import HostSettings
from .stats import PipelineStats
from .tdoa_poller import TdoaPoller, TdoaSnapshot


@dataclass(frozen=True)
class TdoaPollResult:
    """One poll that brought the TDoA table: what the localizer got and what it made."""
    batch: TdoaBatch
    estimate: PositionEstimate | None
    pose: Pose | None


class TdoaPipeline(PipelineLoop[TdoaPollResult, TdoaSnapshot]):
    def __init__(self, transport: Transport, anchors: AnchorSet, settings: HostSettings = HostSettings(),
                 start: tuple[float, float, float] | None = None, configure: bool = True) -> None:
        self.transport = transport
        self.anchors = anchors
        self.settings = settings
        self.poller = TdoaPoller(transport, settings.poll)
        super().__init__(self.poller)
        self.localizer = TdoaLocalizer(settings.localizer.tdoa, anchors, start, settings.localizer.anchor_offsets_m)
        self._configure_deck = configure
        self._opened = False

    @property
    def events(self) -> tuple[StatusEvent, ...]:
        """The range pipeline's anchor events: none here yet (no anchor monitor)."""
        return ()

    @property
    def stats(self) -> PipelineStats:
        return self._tally.snapshot(self.poller.stats, self.transport.restored_connections)

    @property
    def started(self) -> bool:
        """The transport opened and the deck switched to listening."""
        return self._opened

    # --- running

    def start(self) -> None:
        if not self._opened:
            self.transport.open()
            self._configure()
            self._opened = True

    def _configure(self) -> None:
        if self._configure_deck:  # the anchors file's ids, kept by the deck for TWR
            self.poller.configure(self.anchors.ids)

    def close(self) -> None:
        self.poller.close()

    @staticmethod
    def batch(snap: TdoaSnapshot) -> TdoaBatch:
        return TdoaBatch(t=snap.t_received, anchor_a=snap.anchor_a, anchor_b=snap.anchor_b, tdoa_m=snap.tdoa_m,
                         count=snap.count, measured_t=reading_instants(snap.t_reply_s, snap.ages_s, snap.rtt_s))

    def step(self) -> Pose | None:
        """One poll and everything after it."""
        polled = self._poll(self.poller)
        if polled is None:
            return None
        snap, t_ready, wall0 = polled
        batch = self.batch(snap)
        est = self.localizer.update(batch)
        processing = time.perf_counter() - wall0
        pose = None
        if est is not None:
            # From the newest measurement to the end of the processing, added to the clock's
            # reading from before it (as HostPipeline does: a simulated clock stands still).
            newest = float(batch.measured_t.max()) if len(batch) else snap.t_received
            pose = Pose(t=est.t, position=est.position, velocity=est.velocity, roll_deg=None, pitch_deg=None,
                        yaw_deg=None, status=est.status, latency_s=t_ready - newest + processing,
                        covariance=est.covariance)
        self._deliver(lambda: TdoaPollResult(batch, est, pose), pose, processing)
        return pose
