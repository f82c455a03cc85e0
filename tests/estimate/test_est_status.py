"""Anchor status analysis: the bad anchor is named, quickly, and its recovery reported."""
from __future__ import annotations

import numpy as np
import pytest

from uwbloc.estimate.config import LocalizerConfig, MonitorConfig
from uwbloc.estimate.localizer import Localizer
from uwbloc.estimate.status import AnchorMonitor
from uwbloc.estimate.types import FRESH, VALID, RangeBatch

from uwbloc.bench.synthetic import SimConfig, simulate


def monitor_flight(sim: SimConfig, with_estimates: bool = True):  # noqa: ANN201
    flight = simulate(sim)
    loc = Localizer(LocalizerConfig(), flight.anchors)
    mon = AnchorMonitor(flight.anchors.ids)
    events = []
    for b in flight.batches:
        est = loc.update(b) if with_estimates else None
        events += mon.update(b, est)
    return events, mon


def test_dead_anchor_named_within_one_second_and_recovery_reported() -> None:
    events, mon = monitor_flight(SimConfig(duration_s=12.0, dead={3: (5.0, 9.0)}))
    dead = [e for e in events if e.kind == "dead"]
    assert [e.anchor_id for e in dead] == [3]
    assert 5.0 < dead[0].t < 6.0
    assert dead[0].message.startswith("anchor 3: no successful ranging for ")
    assert "dead or out of range" in dead[0].message and "\n" not in dead[0].message
    rec = [e for e in events if e.kind == "recovered"]
    assert [(e.anchor_id, e.condition) for e in rec] == [(3, "dead")]
    assert 9.0 < rec[0].t < 9.1
    assert "ranging again after 4.0 s" in rec[0].message
    assert mon.active() == {}
    # nothing else was reported on a flight with 5 % failures and 2 % outliers
    assert all(e.anchor_id == 3 for e in events)


def test_failing_anchor() -> None:
    events, mon = monitor_flight(SimConfig(duration_s=6.0, anchor_failure_rate={2: 0.7}), with_estimates=False)
    failing = [e for e in events if e.kind == "failing"]
    assert [e.anchor_id for e in failing] == [2]
    assert "of rangings failed over the last 2 s" in failing[0].message
    assert failing[0].t < 2.5
    assert mon.active() == {2: {"failing"}}


def test_biased_anchor_is_reported_with_its_sign() -> None:
    events, _ = monitor_flight(SimConfig(duration_s=6.0, anchor_bias_m={4: 0.6}))
    biased = [e for e in events if e.kind == "biased"]
    assert [e.anchor_id for e in biased] == [4]
    assert "m longer than the position fix" in biased[0].message and "NLOS" in biased[0].message


def _batch(t: float, d: list[float], flags: list[int]) -> RangeBatch:
    return RangeBatch(t, np.array([1, 2, 3, 4]), np.array(d), np.array(flags), np.full(4, t - 0.002), False)


def test_implausible_values_and_never_seen_anchor() -> None:
    mon = AnchorMonitor([1, 2, 3, 4], MonitorConfig(dead_after_s=0.5))
    f = VALID | FRESH
    ev = mon.update(_batch(0.0, [3.0, 70.0, 3.0, 0.0], [f, f, f, 0]))
    assert [(e.anchor_id, e.kind) for e in ev] == [(2, "implausible")]
    assert ev[0].message == "anchor 2: implausible reading 70 m (expected 0-30 m)"
    events = []
    for k in range(1, 60):
        events += mon.update(_batch(0.015 * k, [3.0, 3.1, 3.0, 0.0], [f, f, f, 0]))
    kinds = [(e.anchor_id, e.kind) for e in events]
    assert (2, "recovered") in kinds
    dead = [e for e in events if e.kind == "dead"]
    assert [e.anchor_id for e in dead] == [4]
    assert "since start" in dead[0].message
    assert dead[0].t == pytest.approx(0.51, abs=0.02)
