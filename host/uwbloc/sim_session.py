"""One simulated flight, start to score: the arena, a host pipeline per Crazyflie on its own
simulated link, the recording, and the metrics (what `uwbloc sim` runs).

    session = SimSession(load_scenario(None), out="rec/")
    session.pipeline.on_event(print)               # the HostPipeline's observers, as on hardware
    metrics = session.run(progress=lambda done_s, total_s: ...)

A scenario without `tags:` flies one Crazyflie, recorded and scored as always. With `tags:`
every Crazyflie has its own `HostPipeline` (`session.runs[i].pipeline`), polled on its own
schedule (the hosts' polls spread over one period); the recording gets a folder per Crazyflie
and the metrics a `tags` object keyed by name, beside what the arena measures for all of them
(collisions, airtime use)."""
from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet, save_anchors
from uwbloc.bounded import DEFAULT_CAPACITY
from uwbloc.configfile import ConfigError
from uwbloc.estimate.types import FRESH
from uwbloc.core.tdoa_engines import TdoaAnchorEngine, TdoaTagEngine
from uwbloc.estimate.crlb import CrlbResult
from uwbloc.estimate.tdoa import TdoaBatch, crlb_rmse
from uwbloc.pipeline.pose import Pose
from uwbloc.fileio import write_json
from uwbloc.pipeline.runner import HostPipeline, HostSettings, PollResult
from uwbloc.pipeline.tdoa_runner import TdoaPipeline, TdoaPollResult
from uwbloc.protocol import PROTO_VERSION, STATS_PER_PAGE
from uwbloc.recording import ARENA_COLUMNS, FORMAT, TDOA_HEADER, VERSION, CsvSink, Recorder, write_csv
from uwbloc.report import RunRecord, pipeline_metrics, slot_metrics, table, tags_table
from uwbloc.scenario import Scenario
from uwbloc.sim.airtime import Airtime, AirtimeMeter
from uwbloc.sim.arena import Arena, Ranging, SimCrazyflie
from uwbloc.sim.hosts import HostCoroutines
from uwbloc.sim.link import SimTransport
from uwbloc.sim.ranging_errors import RangingErrors
from uwbloc.sim_setup import host_anchors as host_anchors_from_setup
from uwbloc.truth import TruthCache


class _ScoredRun:
    """A Crazyflie's host side as the session drives it: one poll at a time, each pose scored
    against the simulator's truth and recorded."""

    pipeline: HostPipeline | TdoaPipeline
    recorder: Recorder | None
    truth: TruthCache
    record: RunRecord

    def step(self) -> float | None:
        """One poll and its pose; the pose's time, or None when there was none."""
        self.pipeline.poller.wait_next()
        pose = self.pipeline.step()
        if pose is None:
            return None
        pos, att = self.truth.at(pose.t)
        self.record.add(pose.t, pose.position, pose.status, pos, pose.covariance)
        if self.recorder is not None:
            self._record_estimate(pose)
            self.recorder.row("truth.csv", (f"{pose.t * 1e3:.3f}", *(f"{x:.5f}" for x in pos),
                                            *(f"{x:.4f}" for x in att)))
        return pose.t

    def _record_estimate(self, pose: Pose) -> None:
        """The range pipeline records its own estimates (HostPipeline's recorder)."""


class TagRun(_ScoredRun):
    """One Crazyflie's host side: its link, its pipeline, what it scored and recorded."""

    pipeline: HostPipeline

    def __init__(self, session: SimSession, cf: SimCrazyflie, settings: HostSettings, seed: int,
                 out: Path | None) -> None:
        self.session, self.cf, self.name = session, cf, cf.name
        self.transport = SimTransport(session.arena, session.scenario.link, seed=seed, crazyflie=cf)
        self.recorder = None
        if out is not None:
            spec = cf.spec
            tag = {"name": spec.name, "address": f"{spec.radio_address:010X}", "start_s": spec.start_s}
            meta = {"source": "sim", "scenario": session.scenario.mapping, "proto_version": PROTO_VERSION}
            self.recorder = Recorder(out, meta | ({"tag": tag} if session.scenario.multi else {}))
            save_anchors(out / "anchors.yaml", session.host_anchors)
        arena, channel = session.arena, session.arena.medium.channel
        anchor_nodes = arena.anchors
        self.ranging_errors = RangingErrors(
            lambda a, t: anchor_nodes[a].position(t), cf.trajectory.position_tuple,
            # line of sight by the channel's own record of this Crazyflie's link; without one, by the error
            None if channel is None else lambda a: channel.blocked(cf.node.address, anchor_nodes[a].address))
        cf.keep_rangings = False  # summed as they come: constant memory
        cf.on_ranging = self._on_ranging
        self.pipeline = HostPipeline(self.transport, session.host_anchors, settings, self.recorder)
        self.pipeline.on_batch(self._count_fresh)
        self.truth = TruthCache(cf.truth)
        self.record = RunRecord(capacity=DEFAULT_CAPACITY)
        self.started = False
        self.fresh_poses = 0

    def _on_ranging(self, r: Ranging) -> None:
        self.ranging_errors.add(r)
        if self.recorder is not None:
            self.recorder.row("ranges.csv", (f"{r.t * 1e3:.3f}", r.anchor_id, f"{r.distance_mm / 1000:.3f}"))

    def close(self) -> None:
        self.pipeline.close()

    def _count_fresh(self, result: PollResult) -> None:
        # A pose from a poll that brought at least one new reading (the others are predictions).
        if result.pose is not None and bool((result.batch.flags & FRESH).any()):
            self.fresh_poses += 1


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
        sc = self.session.scenario
        radio = sc.arena.radio
        m = pipeline_metrics(self.pipeline, self.record, sc.anchors,
                             lambda d: np.maximum(np.hypot(radio.range_noise_m, radio.range_noise_per_m * d), 1e-3))
        m["slots"] = slot_metrics(self.pipeline.poller.slot_count, self.pipeline.poller.slot)
        t = self.record.t
        span = t[-1] - t[0] if len(t) > 1 else 0.0
        # Poses from a poll that brought at least one new reading (the others are predictions).
        m["fresh_update_rate_hz"] = (self.fresh_poses - 1) / span if span > 0 and self.fresh_poses > 1 else 0.0
        learnt = m.get("anchors", {})
        m["anchors"] = self.anchor_stats()
        for a, v in learnt.items():  # the host's own estimates beside the truth
            m["anchors"].setdefault(a, {}).update(v)
        m["rangings"] = self.ranging_errors.rangings
        m["good_rangings"] = self.ranging_errors.good_rangings
        yaw = self.yaw_metrics()
        if yaw is not None:
            m["setup"] = {"yaw": yaw}
        return m

    def yaw_metrics(self) -> dict[str, Any] | None:
        """The set-up step's yaw offset against the simulator's truth (None: not measured)."""
        ym = self.pipeline.yaw_measurement
        if ym is None:
            return None
        true_offset = self.session.scenario.arena.attitude.yaw_misalignment_deg
        error = None if ym.offset_deg is None else (ym.offset_deg - true_offset + 180) % 360 - 180
        return {"offset_deg": ym.offset_deg, "true_offset_deg": true_offset, "track_m": ym.track_m,
                "error_deg": error, "note": ym.note}


class TdoaTagRun(_ScoredRun):
    """One listening Crazyflie's host side (scenario `mode: tdoa`): its link, a TdoaPipeline that
    switches its deck to listening and polls the TDoA pages, what it scored and recorded
    (estimates.csv, truth.csv, and tdoa.csv: the polled pair means, `replay --tdoa`'s format)."""

    pipeline: TdoaPipeline

    def __init__(self, session: SimSession, cf: SimCrazyflie, settings: HostSettings, seed: int,
                 out: Path | None) -> None:
        self.session, self.cf, self.name = session, cf, cf.name
        self.settings = settings
        self.transport = SimTransport(session.arena, session.scenario.link, seed=seed, crazyflie=cf)
        self.recorder = None
        self._tdoa_sink: CsvSink | None = None
        if out is not None:
            spec = cf.spec
            tag = {"name": spec.name, "address": f"{spec.radio_address:010X}", "start_s": spec.start_s}
            meta = {"source": "sim", "scenario": session.scenario.mapping, "proto_version": PROTO_VERSION,
                    "mode": "tdoa"}
            self.recorder = Recorder(out, meta | ({"tag": tag} if session.scenario.multi else {}),
                                     files=("estimates.csv", "truth.csv"))
            save_anchors(out / "anchors.yaml", session.host_anchors)
            self._tdoa_sink = CsvSink(out / "tdoa.csv", TDOA_HEADER)
        start = settings.localizer.start_position_m  # its take-off pad, when the scenario gives it
        self.pipeline = TdoaPipeline(self.transport, session.host_anchors, settings,
                                     None if start is None else (start[0], start[1], start[2]))
        self.pipeline.on_batch(self._count)
        self.truth = TruthCache(cf.truth)
        self.record = RunRecord()
        self.started = False
        self.fresh_poses = 0
        self.pair_counts: dict[tuple[int, int], int] = {}
        self.pair_errors: list[float] = []   # each polled pair mean minus the truth (m)
        self.pair_times: list[float] = []

    def _count(self, result: TdoaPollResult) -> None:
        b = result.batch
        if result.pose is not None and len(b):
            self.fresh_poses += 1
        for a, c, n in zip(b.anchor_a.tolist(), b.anchor_b.tolist(), b.count.tolist()):
            self.pair_counts[(a, c)] = self.pair_counts.get((a, c), 0) + n
        self._score_pairs(b)
        if self._tdoa_sink is not None:
            self._tdoa_sink.rows([(f"{t * 1e3:.3f}", a, c, f"{z:.4f}") for t, a, c, z in zip(
                b.measured_t.tolist(), b.anchor_a.tolist(), b.anchor_b.tolist(), b.tdoa_m.tolist())])

    def _score_pairs(self, b: TdoaBatch) -> None:
        """Each polled pair mean against the true distance difference at its time (the
        simulator's truth: the anchors where they are, the Crazyflie's path)."""
        anchors = self.session.arena.anchors
        for t, a, c, z in zip(b.measured_t.tolist(), b.anchor_a.tolist(), b.anchor_b.tolist(), b.tdoa_m.tolist()):
            p = self.cf.trajectory.position_tuple(t)
            truth = math.dist(p, anchors[c].position(t)) - math.dist(p, anchors[a].position(t))
            self.pair_errors.append(z - truth)
            self.pair_times.append(t)

    def _record_estimate(self, pose: Pose) -> None:
        assert self.recorder is not None
        self.recorder.row("estimates.csv", (f"{pose.t * 1e3:.3f}", *(f"{x:.5f}" for x in pose.position)))

    def close(self) -> None:
        self.pipeline.close()
        if self.recorder is not None:
            self.recorder.close()
        if self._tdoa_sink is not None:
            self._tdoa_sink.close()

    def metrics(self) -> dict[str, Any]:
        sc = self.session.scenario
        cfg = self.settings.localizer.tdoa
        t = self.record.t
        span = t[-1] - t[0] if len(t) > 1 else 0.0
        pairs = sorted(self.pair_counts)
        per_poll = np.array([self.pair_counts[p] / span * self.settings.poll.period_s if span > 0 else 1.0
                             for p in pairs])

        def bound_of(path: np.ndarray) -> CrlbResult:
            # one poll's bound for the pairs this Crazyflie measured, at their rates
            return crlb_rmse(sc.anchors, path, pairs, cfg.tdoa_std_m, per_poll, cfg.arrival_share)

        m: dict[str, Any] = {"mode": "tdoa"}
        m.update(pipeline_metrics(self.pipeline, self.record, sc.anchors, cfg.tdoa_std_m,
                                  bound_of if pairs else None))
        m["fresh_update_rate_hz"] = (self.fresh_poses - 1) / span if span > 0 and self.fresh_poses > 1 else 0.0
        node = self.cf.tag_node
        assert node is not None
        # per anchor: what the deck's listener measured of it (its packets, TDoA, clock rate)
        m["anchors"] = {str(v.anchor_id): {"packets": v.packets, "tdoas": v.tdoas, "clock_skew_ppb": v.skew_ppb,
                                           "clock_ready": v.clock_ready} for v in node.tdoa_anchors()}
        engine = node.ctx.tdoa
        m["tdoa"] = {
            "tdoas": int(engine.count.tdoas),
            "tdoa_per_s": int(engine.count.tdoas) / span if span > 0 else 0.0,
            "pairs_per_s": {f"{a}-{b}": round(n / span, 1) for (a, b), n in sorted(self.pair_counts.items())}
            if span > 0 else {},
            "listener": {k: int(getattr(engine.count, k)) for k in TdoaTagEngine.COUNTERS},
            "table_evicted_unread": int(engine.table.count.evicted_unread),
            "pair_error_m": self.pair_error_metrics(),
        }
        return m


    def pair_error_metrics(self, warmup_s: float = 0.5) -> dict[str, Any] | None:
        """The polled pair means against truth, after the listener's first half second (its
        clock estimates converging): bias and spread of the TDoA the host was given."""
        t = np.asarray(self.pair_times)
        err = np.asarray(self.pair_errors)[t >= t[0] + warmup_s] if t.size else np.zeros(0)
        if not err.size:
            return None
        return {"means": int(err.size), "rms": float(np.sqrt(np.mean(err ** 2))), "mean": float(err.mean()),
                "std": float(err.std()), "max_abs": float(np.abs(err).max()),
                "p95_abs": float(np.quantile(np.abs(err), 0.95))}


class SimSession:
    def __init__(self, scenario: Scenario, out: str | Path | None = None,
                 host_anchors: AnchorSet | None = None) -> None:
        """host_anchors: the anchor positions the host believes (e.g. `--anchors FILE`); default:
        what the scenario's set-up step gives (self-localization, or the true positions), once
        for every Crazyflie; `setup_report` says how it went, against the truth."""
        self.setup_report: dict[str, Any] = {"anchors": "given"}
        if host_anchors is None:
            setup = host_anchors_from_setup(scenario.setup, scenario.arena)
            host_anchors = setup.anchors
            self.setup_report = setup.report
            loc = scenario.host.localizer
            if setup.offsets_m and not loc.anchor_offsets_m:  # as `calibrate --host-config` would give
                loc = dataclasses.replace(loc, anchor_offsets_m=setup.offsets_m)
            if setup.position_std_m and not loc.anchor_position_std_m:
                loc = dataclasses.replace(loc, anchor_position_std_m=setup.position_std_m)
            if loc is not scenario.host.localizer:
                scenario = dataclasses.replace(scenario, host=dataclasses.replace(scenario.host, localizer=loc))
        self.scenario = scenario
        self.host_anchors = host_anchors
        if set(self.host_anchors.ids) != set(scenario.anchors.ids):
            raise ConfigError(f"the anchors file has anchors {sorted(self.host_anchors.ids)}, "
                              f"the arena {sorted(scenario.anchors.ids)}")
        self.out = Path(out) if out is not None else None
        self.arena = Arena(scenario.arena)
        self.arena.medium.airtime = AirtimeMeter()
        seed = scenario.arena.seed + 1
        run_of = TdoaTagRun if scenario.arena.mode == "tdoa" else TagRun
        self.runs: list[TagRun | TdoaTagRun] = [
            run_of(self, cf, scenario.host_for(cf.spec), seed + i,
                   None if self.out is None else self.out / cf.name if scenario.multi else self.out)
            for i, cf in enumerate(self.arena.crazyflies)]
        if self.out is not None and scenario.multi:
            self._write_meta()
        self.wall_s = 0.0
        self.t_end = scenario.duration_s  # when the flight ends (set as it starts)
        self._collisions = 0
        self._air = Airtime((), 0.0, 0)  # the flight's (set as it ends)

    # The single Crazyflie's (or the first one's) host side.
    @property
    def pipeline(self) -> HostPipeline | TdoaPipeline:
        return self.runs[0].pipeline

    @property
    def record(self) -> RunRecord:
        return self.runs[0].record

    def _write_meta(self) -> None:
        assert self.out is not None
        tags = [{"name": r.name, "address": f"{r.cf.spec.radio_address:010X}", "start_s": r.cf.spec.start_s}
                for r in self.runs]
        meta = {"format": FORMAT, "version": VERSION, "source": "sim", "scenario": self.scenario.mapping,
                "proto_version": PROTO_VERSION, "tags": tags}
        write_json(self.out / "meta.json", meta)

    def _start_times(self) -> list[float]:
        """Each host starts when its Crazyflie is on; their polls spread over one period."""
        n = len(self.runs)
        return [r.cf.spec.start_s + i * r.pipeline.poller.settings.period_s / n for i, r in enumerate(self.runs)]

    def run(self, progress: Callable[[float, float], None] | None = None) -> dict[str, Any]:
        """Fly the scenario; progress(simulated seconds done, seconds in all) after each pose."""
        sc = self.scenario
        wall0 = time.perf_counter()
        starts = self._start_times()
        meter = self.arena.medium.airtime
        assert meter is not None
        t_end: float | None = None
        try:
            if sc.arena.mode == "tdoa":
                self._run_side_by_side(starts, progress)
            while sc.arena.mode != "tdoa" and (t_end is None or self.arena.now < t_end):
                # The earliest of every host's next step: starting, or its next poll.
                i = min(range(len(self.runs)), key=lambda k: self.runs[k].pipeline.poller.next_due()
                        if self.runs[k].started else starts[k])
                run = self.runs[i]
                if not run.started:
                    if t_end is not None and starts[i] >= t_end:  # switched on too late to fly
                        starts[i] = float("inf")  # (t_end is set: another host runs till then)
                        continue
                    self.arena.run_until(starts[i])
                    run.pipeline.start()
                    run.started = True
                    if t_end is None:
                        t_end = self.t_end = self.arena.now + sc.duration_s
                        meter.until = t_end
                    continue
                t = run.step()
                if t is not None and progress is not None:
                    progress(t, sc.duration_s)
            self.wall_s = time.perf_counter() - wall0
            # the flight's, not the stats polls' after it
            self._collisions = self.arena.medium.collisions
            self._air = meter.result(min(self.t_end, self.arena.now))
            self.arena.medium.airtime = None
            metrics = self.metrics()
        finally:
            for r in self.runs:
                r.close()
        self._write_results(metrics)
        return metrics

    def _run_side_by_side(self, starts: list[float], progress: Callable[[float, float], None] | None) -> None:
        """Every host a coroutine of its own (sim/hosts.py), as on separate computers: ten hosts'
        round trips overlap instead of queueing behind each other in one loop."""
        sc = self.scenario
        t_end = self.t_end = min(starts) + sc.duration_s

        def host(run: TagRun | TdoaTagRun, start: float) -> None:
            if start >= t_end:  # switched on too late to fly
                return
            self.arena.run_until(start)
            run.pipeline.start()
            run.started = True
            while self.arena.now < t_end:
                t = run.step()
                if t is not None and progress is not None:
                    progress(t, sc.duration_s)

        self.arena.hosts = HostCoroutines(self.arena.loop)
        try:
            self.arena.hosts.run([functools.partial(host, r, s) for r, s in zip(self.runs, starts)])
        finally:
            self.arena.hosts = None

    def arena_metrics(self) -> dict[str, Any]:
        sc, air = self.scenario, self._air
        return {
            "sim_speed_x": sc.duration_s / self.wall_s if self.wall_s > 0 else None,
            "frames": {"on_air": air.frames, "collisions": self._collisions},
            "airtime": air.to_dict(),
            "out_of_slot": sum(e.counters["out_of_slot"] for e in self.arena.anchor_engines.values()),
        } | self.tdoa_anchor_metrics()

    def tdoa_anchor_metrics(self) -> dict[str, Any]:
        """A TDoA room's anchors: their engines' counters, summed (packets sent, late slots, ...)."""
        engines = self.arena.tdoa_anchors.values()
        if not engines:
            return {}
        totals = {k: sum(e.counters[k] for e in engines) for k in TdoaAnchorEngine.COUNTERS}
        span = min(self.t_end, self.arena.now)
        return {"mode": "tdoa", "tdoa_anchors": totals | {
            "packets_per_s": totals["sent"] / span if span > 0 else 0.0,
            "cycle": {"slot_count": self.scenario.arena.tdoa.slot_count or len(self.scenario.anchors.ids),
                      "slot_us": self.scenario.arena.tdoa.slot_us}}}

    def metrics(self) -> dict[str, Any]:
        sc = self.scenario
        m: dict[str, Any] = {"source": sc.source, "duration_s": sc.duration_s, "seed": sc.arena.seed}
        if sc.multi:
            m["tags"] = {r.name: r.metrics() for r in self.runs}
        else:
            m.update(self.runs[0].metrics())
        m["setup"] = dict(self.setup_report) | m.get("setup", {})  # the anchors (and one Crazyflie's yaw)
        m.update(self.arena_metrics())
        return m

    def _write_results(self, metrics: dict[str, Any]) -> None:
        if self.out is None:
            return
        if self.scenario.multi:
            for r in self.runs:
                assert r.recorder is not None
                r.recorder.write_json("metrics.json", metrics["tags"][r.name] | {"source": self.scenario.source})
            write_json(self.out / "metrics.json", metrics)
        else:
            recorder = self.runs[0].recorder
            assert recorder is not None
            recorder.write_json("metrics.json", metrics)
        rows = [(f"{k * 1000:.3f}", f"{share:.5f}") for k, share in enumerate(metrics["airtime"]["per_second"])]
        write_csv(self.out / "airtime.csv", ARENA_COLUMNS["airtime.csv"], rows)

    def summary(self, metrics: dict[str, Any]) -> str:
        title = f"uwbloc sim: {self.scenario.source}, {self.scenario.duration_s:.1f} s simulated in {self.wall_s:.1f} s"
        if self.scenario.multi:
            return tags_table(metrics, title)
        return table(metrics, title)


def fly_alone(scenario: Scenario, name: str) -> dict[str, Any]:
    """The metrics of one of the scenario's Crazyflies flown with the room to itself and no
    slots (as one Crazyflie flies today), ranging (TWR) also in a TDoA room: the reference its
    accuracy among the others is judged against (docs/multi-tag.md, docs/tdoa.md)."""
    spec = next(t for t in scenario.arena.tags if t.name == name)
    alone = dataclasses.replace(scenario, arena=dataclasses.replace(scenario.arena, tags=(spec,), mode="twr"),
                                host=dataclasses.replace(scenario.host, slot_count=0, slot=None), slots={})
    return dict(SimSession(alone).run()["tags"][name])


def compare_alone(scenario: Scenario, metrics: dict[str, Any]) -> None:
    """Adds to each Crazyflie of `metrics["tags"]` its accuracy alone and the ratio to it."""
    for name, m in metrics["tags"].items():
        ref = fly_alone(scenario, name)
        m["alone"] = {k: ref.get(k) for k in ("rmse_m", "p95_m", "crlb_rmse_m", "update_rate_hz",
                                               "fresh_update_rate_hz", "good_rangings")}
        rmse, alone = (m.get("rmse_m") or {}).get("3d"), (ref.get("rmse_m") or {}).get("3d")
        m["rmse_vs_alone"] = rmse / alone if rmse is not None and alone else None
