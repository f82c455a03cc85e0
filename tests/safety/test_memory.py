"""The daemon runs in constant memory (a whole lesson), measured as the user
runs it: `uwbloc run --uri sim://?fast` on simulated time, resident memory after 60 s and at the end.
The full hour is `uwbloc bench --memory 3600` (docs/metrics.md); CI runs five minutes."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from uwbloc.bounded import Decimated
from uwbloc.report import RunRecord, accuracy
from uwbloc.scenario import load_scenario

from .conftest import uwbloc


def test_run_on_simulated_time_keeps_its_memory(tmp_path: Path) -> None:
    r = uwbloc("run", "--uri", "sim://?fast", "--duration", "300", "--quiet", "--json", str(tmp_path / "m.json"),
               timeout=300)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["run_s"] == pytest.approx(300, abs=0.1) and m["poses"] > 300 * 50
    mem = m["memory_mb"]
    assert mem["end"] <= 1.10 * mem["after_60s"], mem


def test_a_bounded_record_scores_as_the_full_one() -> None:
    rng = np.random.default_rng(3)
    anchors = load_scenario(None).anchors
    full, bounded = RunRecord(), RunRecord(capacity=256)
    for k in range(20_000):
        t = k * 0.015
        truth = (3.0 + np.sin(t), 3.0 + np.cos(t), 1.0)
        est = np.asarray(truth) + rng.normal(0, 0.05, 3) + (0.5 if k % 997 == 0 else 0.0)
        for rec in (full, bounded):
            rec.add(t, est, "ok" if k % 10 else "coasting", truth)
    assert len(bounded.t) <= 256 and bounded.seen == 20_000
    a, b = accuracy(full, anchors, 0.05), accuracy(bounded, anchors, 0.05)
    for key in ("x", "y", "z", "3d"):
        assert b["rmse_m"][key] == pytest.approx(a["rmse_m"][key], rel=1e-9)   # exact running sums
    assert b["max_m"] == pytest.approx(a["max_m"]) and b["count"] == a["count"]
    assert b["p95_m"] == pytest.approx(a["p95_m"], rel=0.1)                     # from the kept poses
    assert bounded.status_counts == {"ok": 18_000, "coasting": 2_000}


def test_decimated_keeps_an_even_spread() -> None:
    d: Decimated[int] = Decimated(64)
    for i in range(10_000):
        d.append(i)
    assert 32 <= len(d) < 64 and d[0] == 0
    assert len(set(np.diff(d))) == 1 and d[-1] > 9000  # evenly spaced, to the end
