"""Replaying recorded TDoA through the host's TDoA pipeline (`uwbloc replay --tdoa`).

A TDoA log (recording.load_tdoa) has one row per measurement, `t_ms,anchor_a,anchor_b,tdoa_m`
with tdoa_m = distance to anchor_b minus distance to anchor_a (what a Crazyflie's estTDOA event
logs as idA, idB, distanceDiff; `uwbloc import usd` writes it). The replay feeds the rows into
the deck's own TDoA table (the C core) at their times and polls it every period through the
deck's own pages, so the host sees what it would have polled from the Crazyflie.
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.core.engines import NullRadio
from uwbloc.core.tdoa_engines import TdoaTagEngine, TdoaTagSettings
from uwbloc.estimate.crlb import CrlbResult
from uwbloc.estimate.tdoa import crlb_rmse
from uwbloc.pipeline.runner import HostSettings
from uwbloc.pipeline.tdoa_runner import TdoaPipeline
from uwbloc.protocol import PAN_ID
from uwbloc.recording import TdoaLog
from uwbloc.replay import LogTransport, TruthAt, play
from uwbloc.report import pipeline_metrics


class TdoaReplayTransport(LogTransport):
    uri = "replay://tdoa"

    def __init__(self, log: TdoaLog, period_s: float | None = None) -> None:
        super().__init__(log.t_s, period_s)
        self.log = log
        self.deck = TdoaTagEngine(NullRadio(), TdoaTagSettings(pan_id=PAN_ID))

    def _feed(self, i: int) -> None:
        log = self.log
        self.deck.table_add(int(log.anchor_a[i]), int(log.anchor_b[i]), int(log.tdoa_um[i]), round(log.t_s[i] * 1e6))

    def _answer(self, packet: bytes, now_us: int) -> bytes:
        return self.deck.handle_app(packet, now_us)

    @property
    def evicted_unread(self) -> int:
        """Pairs the deck's table dropped before a poll read them (the table was full)."""
        return self.deck.table_counters["evicted_unread"]


def run_tdoa_replay(anchors: AnchorSet, log: TdoaLog, settings: HostSettings, out: str | Path,
                    truth: TruthAt | None = None, start: tuple[float, float, float] | None = None,
                    progress: Callable[[float, float], None] | None = None) -> dict[str, Any]:
    """Replay `log` through the TDoA pipeline, write estimates to `out`; returns the metrics."""
    transport = TdoaReplayTransport(log, settings.poll.period_s)
    pipeline = TdoaPipeline(transport, anchors, settings, start, configure=False)  # the log's table, as it is
    record, duration = play(pipeline, transport, out, truth, progress)
    cfg = settings.localizer.tdoa
    rates = log.pair_rates()
    pairs = list(rates)
    per_poll = np.array([rates[p] * settings.poll.period_s for p in pairs])  # expected counts (may be < 1)

    def bound_of(path: np.ndarray) -> CrlbResult:
        # one poll's bound for the log's pairs at their rates and the configured TDoA noise
        return crlb_rmse(anchors, path, pairs, cfg.tdoa_std_m, per_poll, cfg.arrival_share)

    metrics: dict[str, Any] = {"source": "replay", "mode": "tdoa", "duration_s": duration}
    metrics.update(pipeline_metrics(pipeline, record, anchors, cfg.tdoa_std_m, bound_of))
    metrics["tdoa"] = {"rows": len(log.t_s), "rows_used": transport.rows_seen,
                       "pairs": {f"{a}-{b}": round(r, 2) for (a, b), r in rates.items()},
                       "table_evicted_unread": transport.evicted_unread,
                       "start": None if start is None else [float(x) for x in start]}
    return metrics
