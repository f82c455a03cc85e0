"""What a pipeline reports of its run: `PipelineStats`, a snapshot of its counters, and the
`PoseTally` both pipelines (ranges, TDoA) keep as they make poses."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .poller import PollStats
from .pose import Pose


@dataclass(frozen=True)
class Summary:
    """Percentiles of a series of durations (seconds); None while the series is empty."""
    count: int
    p50_s: float | None
    p99_s: float | None
    max_s: float | None

    @classmethod
    def of(cls, values: list[float]) -> Summary:
        if not values:
            return cls(0, None, None, None)
        p50, p99 = np.percentile(values, (50, 99))
        return cls(len(values), float(p50), float(p99), float(max(values)))


@dataclass(frozen=True)
class PollCounters:
    ticks: int          # polls started
    skipped: int        # polls left out because the loop fell more than a period behind
    timeouts: int       # requests that got no reply in time
    bad_replies: int    # replies that did not decode
    rate_hz: float
    jitter_ms: float    # standard deviation of each poll's start against its schedule

    @classmethod
    def of(cls, ps: PollStats) -> PollCounters:
        return cls(ps.ticks, ps.skipped, ps.timeouts, ps.bad_replies, ps.rate_hz, ps.jitter_ms)


@dataclass(frozen=True)
class PipelineStats:
    """A snapshot of a pipeline's counters (`HostPipeline.stats`, `TdoaPipeline.stats`)."""
    poses: int
    ok_poses: int                      # poses with status "ok" (safe to fly on)
    update_rate_hz: float
    latency: Summary                   # newest ranging used -> pose delivered
    processing: Summary                # host time per poll, from the reply to the pose
    polls: PollCounters
    restored_connections: int          # times the link came back after a loss
    host_corrections: dict[int, int]   # per anchor id: readings the host limited by eq. 5.2


class PoseTally:
    """The pose counters of a run: poses, ok poses, update rate, latency, processing time."""

    def __init__(self) -> None:
        self._poses = 0
        self._ok_poses = 0
        self._t_first: float | None = None
        self._t_last: float | None = None
        self._latency_s: list[float] = []
        self._processing_s: list[float] = []

    def add(self, pose: Pose, processing_s: float) -> None:
        self._poses += 1
        self._ok_poses += pose.ok
        self._t_first = pose.t if self._t_first is None else self._t_first
        self._t_last = pose.t
        self._latency_s.append(pose.latency_s)
        self._processing_s.append(processing_s)

    def snapshot(self, polls: PollStats, restored_connections: int = 0,
                 host_corrections: dict[int, int] | None = None) -> PipelineStats:
        rate = 0.0
        if self._t_first is not None and self._t_last is not None and self._t_last > self._t_first:
            rate = (self._poses - 1) / (self._t_last - self._t_first)
        return PipelineStats(
            poses=self._poses, ok_poses=self._ok_poses, update_rate_hz=rate,
            latency=Summary.of(self._latency_s), processing=Summary.of(self._processing_s),
            polls=PollCounters.of(polls), restored_connections=restored_connections,
            host_corrections=dict(host_corrections or {}))
