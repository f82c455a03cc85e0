"""What a pipeline reports of its run: `PipelineStats`, a snapshot of its counters, and the
`PoseTally` both pipelines (ranges, TDoA) keep as they make poses. The tally runs in constant
memory (a daemon runs for hours): counts and maxima are exact, the percentiles come from evenly
spread samples (uwbloc.bounded)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwbloc.bounded import Decimated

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
    def of(cls, values: Sequence[float], count: int | None = None, max_s: float | None = None) -> Summary:
        """Of `values`, or of a series of `count` values of which `values` are a sample and
        `max_s` the largest."""
        if not values:
            return cls(0, None, None, None)
        p50, p99 = np.percentile(values, (50, 99))
        return cls(len(values) if count is None else count, float(p50), float(p99),
                   float(max(values)) if max_s is None else max_s)


class _Durations:
    """A series of durations in constant memory: exact count and maximum, a sample for the rest."""

    def __init__(self) -> None:
        self.sample: Decimated[float] = Decimated()
        self.max_s = float("-inf")

    def add(self, v: float) -> None:
        self.sample.append(v)
        self.max_s = max(self.max_s, v)

    def summary(self) -> Summary:
        return Summary.of(self.sample, self.sample.seen, self.max_s)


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
        self._latency_s = _Durations()
        self._processing_s = _Durations()

    def add(self, pose: Pose, processing_s: float) -> None:
        self._poses += 1
        self._ok_poses += pose.ok
        self._t_first = pose.t if self._t_first is None else self._t_first
        self._t_last = pose.t
        self._latency_s.add(pose.latency_s)
        self._processing_s.add(processing_s)

    def snapshot(self, polls: PollStats, restored_connections: int = 0,
                 host_corrections: dict[int, int] | None = None) -> PipelineStats:
        rate = 0.0
        if self._t_first is not None and self._t_last is not None and self._t_last > self._t_first:
            rate = (self._poses - 1) / (self._t_last - self._t_first)
        return PipelineStats(
            poses=self._poses, ok_poses=self._ok_poses, update_rate_hz=rate,
            latency=self._latency_s.summary(), processing=self._processing_s.summary(),
            polls=PollCounters.of(polls), restored_connections=restored_connections,
            host_corrections=dict(host_corrections or {}))
