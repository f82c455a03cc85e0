"""One simulated flight, start to score: the arena, the host pipeline on the simulated link,
the recording, and the metrics (what `uwbloc sim` runs)."""
from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from uwbloc.anchors import AnchorSet, save_anchors
from uwbloc.bounded import DEFAULT_CAPACITY
from uwbloc.configfile import ConfigError
from uwbloc.estimate.status import StatusEvent
from uwbloc.pipeline.runner import HostPipeline
from uwbloc.protocol import PROTO_VERSION
from uwbloc.recording import Recorder
from uwbloc.report import RunRecord, pipeline_metrics, table
from uwbloc.scenario import Scenario
from uwbloc.truth import TruthCache

from .arena import Arena, Ranging
from .link import SimTransport
from .ranging_errors import RangingErrors


class SimSession:
    def __init__(self, scenario: Scenario, out: str | Path | None = None, quiet: bool = False,
                 host_anchors: AnchorSet | None = None) -> None:
        """host_anchors: the anchor positions the host believes (default: the true ones)."""
        self.scenario = scenario
        self.host_anchors = host_anchors if host_anchors is not None else scenario.anchors
        if set(self.host_anchors.ids) != set(scenario.anchors.ids):
            raise ConfigError(f"the anchors file has anchors {sorted(self.host_anchors.ids)}, "
                              f"the arena {sorted(scenario.anchors.ids)}")
        self.quiet = quiet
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
        self.pipeline = HostPipeline(self.transport, self.host_anchors, scenario.host, self.recorder,
                                     on_event=self._print_event)
        self.truth = TruthCache(self.arena.crazyflie.truth)
        self.record = RunRecord(capacity=DEFAULT_CAPACITY)
        self.wall_s = 0.0

    def _on_ranging(self, r: Ranging) -> None:
        self.ranging_errors.add(r)
        if self.recorder is not None:
            self.recorder.row("ranges.csv", (f"{r.t * 1e3:.3f}", r.anchor_id, f"{r.distance_mm / 1000:.3f}"))

    def _print_event(self, ev: StatusEvent) -> None:
        if not self.quiet:
            print(f"t={ev.t:7.2f} s  {ev.message}", file=sys.stderr)

    def run(self) -> dict[str, Any]:
        from uwbloc.cli.progress import Progress

        sc = self.scenario
        progress = Progress("sim", sc.duration_s, enabled=not self.quiet)
        wall0 = time.perf_counter()
        try:
            for pose in self.pipeline.run(sc.duration_s):
                (pos, att) = self.truth.at(pose.t)
                self.record.add(pose.t, pose.position, pose.status, pos)
                if self.recorder is not None:
                    self.recorder.row("truth.csv", (f"{pose.t * 1e3:.3f}", *(f"{x:.5f}" for x in pos),
                                                    *(f"{x:.4f}" for x in att)))
                progress.update(pose.t, f"{pose.t / max(time.perf_counter() - wall0, 1e-9):.0f}x real time")
            self.wall_s = time.perf_counter() - wall0
            progress.done()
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
        host_corrections = self.pipeline.localizer.correction.counts \
            if hasattr(self.pipeline.localizer.correction, "counts") else None
        for page in pages:
            for e in page.entries:
                if e.anchor_id == 0:
                    continue
                corrected = e.corrections
                if host_corrections is not None:
                    corrected += int(host_corrections[self.host_anchors.ids.index(e.anchor_id)])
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
