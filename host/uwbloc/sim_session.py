"""One simulated flight, start to score: the arena, the host pipeline on the simulated link,
the recording, and the metrics (what `uwbloc sim` runs).

    session = SimSession(load_scenario(None), out="rec/")
    session.pipeline.on_event(print)               # the HostPipeline's observers, as on hardware
    metrics = session.run(progress=lambda done_s, total_s: ...)
"""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from uwbloc.anchors import AnchorSet, save_anchors
from uwbloc.bounded import DEFAULT_CAPACITY
from uwbloc.configfile import ConfigError
from uwbloc.pipeline.runner import HostPipeline
from uwbloc.protocol import PROTO_VERSION, STATS_PER_PAGE
from uwbloc.recording import Recorder
from uwbloc.report import RunRecord, pipeline_metrics, table
from uwbloc.scenario import Scenario
from uwbloc.sim.arena import Arena, Ranging
from uwbloc.sim.link import SimTransport
from uwbloc.sim.ranging_errors import RangingErrors
from uwbloc.truth import TruthCache


class SimSession:
    def __init__(self, scenario: Scenario, out: str | Path | None = None,
                 host_anchors: AnchorSet | None = None) -> None:
        """host_anchors: the anchor positions the host believes (default: the true ones)."""
        self.scenario = scenario
        self.host_anchors = host_anchors if host_anchors is not None else scenario.anchors
        if set(self.host_anchors.ids) != set(scenario.anchors.ids):
            raise ConfigError(f"the anchors file has anchors {sorted(self.host_anchors.ids)}, "
                              f"the arena {sorted(scenario.anchors.ids)}")
        self.arena = Arena(scenario.arena)
        self.transport = SimTransport(self.arena, scenario.link, seed=scenario.arena.seed + 1)
        self.recorder = None
        if out is not None:
            self.recorder = Recorder(out, {"source": "sim", "scenario": scenario.mapping,
                                           "proto_version": PROTO_VERSION})
            save_anchors(Path(out) / "anchors.yaml", self.host_anchors)
        self.ranging_errors = RangingErrors(scenario.anchors, self.arena.crazyflie.trajectory.position_tuple)
        self.arena.crazyflie.keep_rangings = False  # summed as they come: constant memory
        self.arena.crazyflie.on_ranging = self._on_ranging
        self.pipeline = HostPipeline(self.transport, self.host_anchors, scenario.host, self.recorder)
        self.truth = TruthCache(self.arena.crazyflie.truth)
        self.record = RunRecord(capacity=DEFAULT_CAPACITY)
        self.wall_s = 0.0

    def _on_ranging(self, r: Ranging) -> None:
        self.ranging_errors.add(r)
        if self.recorder is not None:
            self.recorder.row("ranges.csv", (f"{r.t * 1e3:.3f}", r.anchor_id, f"{r.distance_mm / 1000:.3f}"))

    def run(self, progress: Callable[[float, float], None] | None = None) -> dict[str, Any]:
        """Fly the scenario; progress(simulated seconds done, seconds in all) after each pose."""
        sc = self.scenario
        wall0 = time.perf_counter()
        try:
            for pose in self.pipeline.run(sc.duration_s):
                (pos, att) = self.truth.at(pose.t)
                self.record.add(pose.t, pose.position, pose.status, pos)
                if self.recorder is not None:
                    self.recorder.row("truth.csv", (f"{pose.t * 1e3:.3f}", *(f"{x:.5f}" for x in pos),
                                                    *(f"{x:.4f}" for x in att)))
                if progress is not None:
                    progress(pose.t, sc.duration_s)
            self.wall_s = time.perf_counter() - wall0
            metrics = self.metrics()
        finally:
            self.pipeline.close()
        if self.recorder is not None:
            self.recorder.write_json("metrics.json", metrics)
        return metrics

    def anchor_stats(self) -> dict[str, Any]:
        """Per anchor: the deck's counters, and the error of its readings against truth."""
        out: dict[str, Any] = {}
        try:
            pages = self.pipeline.poller.stats_pages()
        except Exception:  # the deck's statistics are a bonus; the run stands without them
            pages = []
        host_corrections = self.pipeline.stats.host_corrections
        for page in pages:
            # entries past the configured anchors are unused (anchor id 0 is an anchor like any other)
            for e in page.entries[:max(0, page.anchor_total - page.page * STATS_PER_PAGE)]:
                corrected = e.corrections + host_corrections.get(e.anchor_id, 0)
                out[str(e.anchor_id)] = {
                    "rangings": e.rangings,
                    "bad_readings": e.failures,
                    "success_rate": 1 - e.failures / e.rangings if e.rangings else None,
                    "corrected": corrected,
                    **self.ranging_errors.stats(e.anchor_id),
                }
        return out

    def metrics(self) -> dict[str, Any]:
        sc = self.scenario
        m: dict[str, Any] = {"source": sc.source, "duration_s": sc.duration_s, "seed": sc.arena.seed}
        m.update(pipeline_metrics(self.pipeline, self.record, sc.anchors, sc.arena.radio.range_noise_m or 1e-3))
        m["anchors"] = self.anchor_stats()
        m["sim_speed_x"] = sc.duration_s / self.wall_s if self.wall_s > 0 else None
        m["frames"] = {"on_air": self.arena.medium.frames_on_air, "collisions": self.arena.medium.collisions}
        return m

    def summary(self, metrics: dict[str, Any]) -> str:
        return table(metrics, f"uwbloc sim: {self.scenario.source}, {self.scenario.duration_s:.1f} s simulated "
                              f"in {self.wall_s:.1f} s")
