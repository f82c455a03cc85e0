"""Replaying recorded ranges through the host pipeline (`uwbloc replay`).

A real tag logs one row per ranging (`t_ms,anchor_id,distance_m`, 0 = bad reading), anchors in
any order. The replay feeds those rows into the deck's own distance table (the C core, through
cffi) at their times and polls it every period through the deck's own app server, so the host
sees byte for byte what it would have polled from the Crazyflie. `LogTransport` and `play` are
the parts a TDoA replay (replay_tdoa.py) shares.
"""
from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.core.engines import NullRadio, TagEngine, TagSettings
from uwbloc.fileio import atomic_path
from uwbloc.link.clock import SteppedClock
from uwbloc.link.transport import MAX_PACKET, Clock, LinkError, Transport
from uwbloc.pipeline.pose import Pose
from uwbloc.pipeline.runner import HostPipeline, HostSettings
from uwbloc.pipeline.stats import PipelineStats
from uwbloc.recording import CsvSink, RangeLog
from uwbloc.report import RunRecord, pipeline_metrics

TruthAt = Callable[[float], "tuple[float, float, float] | None"]


class LogTransport(Transport):
    """A recording played back as the Crazyflie: before every request the logged rows up to the
    log clock's time go into the deck's own table (`_feed`), and the deck's own code answers
    (`_answer`). Sleeping advances the log clock.

    With `period_s` the clock starts on the log clock's grid of polls (a multiple of the period,
    where a host started with the log's clock polls: a simulated recording's host did), not at
    the first row: which readings a poll sees, and so the estimate to the centimetre, depends on
    that phase, and a replay should not depend on where the log happens to begin."""

    uri = "replay://"

    def __init__(self, t_s: np.ndarray, period_s: float | None = None) -> None:
        self._t_s = t_s
        self._next = 0
        t0 = float(t_s[0])
        self._clock = SteppedClock(t0 if period_s is None else float(np.floor(t0 / period_s)) * period_s)
        self.rows_seen = 0

    @property
    def clock(self) -> Clock:
        return self._clock

    @property
    def t_end(self) -> float:
        return float(self._t_s[-1])

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    @abstractmethod
    def _feed(self, i: int) -> None:
        """Row i of the log into the deck's table."""

    @abstractmethod
    def _answer(self, packet: bytes, now_us: int) -> bytes:
        """The deck's reply to an app-channel request."""

    def request(self, packet: bytes, timeout_s: float, accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        if len(packet) > MAX_PACKET:
            raise LinkError("packet does not fit the app channel")
        now = self._clock.t
        t_s, i = self._t_s, self._next
        while i < len(t_s) and t_s[i] <= now:
            self._feed(i)
            i += 1
        self.rows_seen += i - self._next
        self._next = i
        reply = self._answer(packet, round(now * 1e6))
        return reply if accept is None or accept(reply) else None


class ReplayTransport(LogTransport):
    def __init__(self, log: RangeLog, anchor_ids: tuple[int, ...], period_s: float | None = None) -> None:
        super().__init__(log.t_s, period_s)
        self.log = log
        # The deck's own engine and table, with the deck's settings (the engine-parameter table).
        self.deck = TagEngine(NullRadio(), TagSettings(anchor_ids=anchor_ids))
        self._index = {a: i for i, a in enumerate(anchor_ids)}

    @property
    def rangings_seen(self) -> int:
        return self.rows_seen

    def _feed(self, i: int) -> None:
        log = self.log
        self.deck.table_update(self._index[int(log.anchor_id[i])], int(log.distance_mm[i]), round(log.t_s[i] * 1e6))

    def _answer(self, packet: bytes, now_us: int) -> bytes:
        return self.deck.handle_app(packet, now_us)


class Playable(Protocol):
    """A pipeline `play` can run: HostPipeline or TdoaPipeline."""

    def run(self, duration_s: float | None = None) -> Iterator[Pose]: ...

    def close(self) -> None: ...


def play(pipeline: Playable, transport: LogTransport, out: str | Path, truth: TruthAt | None,
         progress: Callable[[float, float], None] | None) -> tuple[RunRecord, float]:
    """Run a pipeline over a log transport to its end, writing estimates to `out` and pairing
    them with the truth; returns the record and the log's duration. An earlier `out` stays as it
    was until the new one is whole."""
    record = RunRecord()
    t0 = transport.clock.now()
    duration = transport.t_end - t0
    with atomic_path(out) as partial:
        sink = CsvSink(partial, ("t_ms", "x_m", "y_m", "z_m"))
        try:
            for pose in pipeline.run(duration):
                p = pose.position
                sink.row((f"{pose.t * 1e3:.3f}", f"{p[0]:.5f}", f"{p[1]:.5f}", f"{p[2]:.5f}"))
                if truth is not None:
                    tr = truth(pose.t)
                    if tr is not None:
                        record.add(pose.t, p, pose.status, tr, pose.covariance)
                if progress is not None:
                    progress(pose.t - t0, duration)
        finally:
            sink.close()
            pipeline.close()
    return record, duration


def run_replay(anchors: AnchorSet, log: RangeLog, settings: HostSettings, out: str | Path,
               truth: TruthAt | None = None,
               progress: Callable[[float, float], None] | None = None) -> dict[str, Any]:
    """Replay `log` through the pipeline, write estimates to `out`; returns the metrics.
    truth(t): the true position at t, or None where there is none (e.g. `TruthTrack.at`)."""
    transport = ReplayTransport(log, anchors.ids, settings.poll.period_s)
    pipeline = HostPipeline(transport, anchors, settings)
    record, duration = play(pipeline, transport, out, truth, progress)
    metrics: dict[str, Any] = {"source": "replay", "duration_s": duration}
    metrics.update(pipeline_metrics(pipeline, record, anchors, settings.localizer.range_std_m))
    metrics["anchors"] = anchor_counts(log, anchors.ids, pipeline.stats)
    return metrics


def anchor_counts(log: RangeLog, anchor_ids: tuple[int, ...], stats: PipelineStats) -> dict[str, Any]:
    """Per anchor: rangings in the log, bad readings among them, readings the host corrected."""
    out = {}
    for a in anchor_ids:
        mine = log.distance_mm[log.anchor_id == a]
        bad = int(np.sum(mine == 0))
        out[str(a)] = {"rangings": int(mine.size), "bad_readings": bad,
                       "success_rate": 1 - bad / mine.size if mine.size else None,
                       "corrected": stats.host_corrections.get(a, 0)}
    return out
