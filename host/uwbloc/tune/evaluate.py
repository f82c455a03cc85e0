"""Scoring one set of localizer settings on one recording, exactly as `uwbloc replay --truth`
scores it, but fast enough to try dozens of settings.

The poller, the emulated distance table and the batches they make do not depend on the
localizer's settings, so the replay runs once (the same `ReplayTransport` and `HostPipeline`
as `run_replay`) and the batches the localizer received are kept (`HostPipeline.on_batch`).
Each candidate is then a fresh `Localizer` over those batches, scored by the same
`report.accuracy`. The first
evaluation re-scores the capture run's own settings and must reproduce its poses exactly.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.config import LocalizerConfig
from uwbloc.estimate.localizer import Localizer
from uwbloc.estimate.types import RangeBatch
from uwbloc.pipeline.runner import HostPipeline, HostSettings
from uwbloc.recording import RangeLog
from uwbloc.replay import ReplayTransport, TruthAt
from uwbloc.report import RunRecord, accuracy


class TuneError(ValueError):
    """The recording or the request cannot be tuned (one line, for the user)."""


@dataclass(frozen=True)
class Score:
    rmse_3d: float
    metrics: dict[str, Any]   # report.accuracy's dict (rmse_m, p95_m, max_m, ...)
    scored: int               # poses with truth after the warm-up

    @property
    def objective(self) -> float:
        return self.rmse_3d


class Evaluator:
    def __init__(self, anchors: AnchorSet, log: RangeLog, truth: TruthAt, base: HostSettings) -> None:
        self.anchors, self.truth, self.base = anchors, truth, base
        transport = ReplayTransport(log, anchors.ids, base.poll.period_s)
        pipeline = HostPipeline(transport, anchors, base)
        self.batches: list[RangeBatch] = []
        pipeline.on_batch(lambda result: self.batches.append(result.batch))
        reference = RunRecord()
        try:
            for pose in pipeline.run(transport.t_end - transport.clock.now()):
                self._add(reference, pose.t, pose.position, pose.status)
        finally:
            pipeline.close()
        if not reference.truth:
            raise TuneError("no estimate falls inside truth.csv's time span: nothing to score against")
        self._reference = reference
        self.evaluations = 0

    def _add(self, rec: RunRecord, t: float, position: np.ndarray, status: str) -> None:
        tr = self.truth(t)
        if tr is not None:  # as run_replay: only poses with truth are scored
            rec.add(t, position, status, tr)

    def record(self, config: LocalizerConfig) -> RunRecord:
        loc = Localizer(config, self.anchors)
        rec = RunRecord()
        for batch in self.batches:
            est = loc.update(batch)
            if est is not None:
                self._add(rec, est.t, est.position, est.status)
        return rec

    def score(self, config: LocalizerConfig) -> Score:
        self.evaluations += 1
        rec = self.record(config)
        if not rec.truth:
            return Score(float("inf"), {}, 0)
        m = accuracy(rec, self.anchors, config.range_std_m)
        return Score(float(m["rmse_m"]["3d"]), m, int(m["count"]))

    def check_reproduces_capture(self) -> None:
        """The capture run's settings over the kept batches must give the same poses."""
        rec = self.record(self.base.localizer)
        ref = self._reference
        same = len(rec.t) == len(ref.t) and np.array_equal(np.asarray(rec.t), np.asarray(ref.t)) \
            and np.array_equal(np.asarray(rec.est), np.asarray(ref.est))
        if not same:
            raise RuntimeError("the localizer over the kept batches differs from the replay: "
                               "tuning would not be honest")
