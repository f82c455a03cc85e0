"""Simulated flights through the whole host pipeline, scored against ground truth and the
Cramer-Rao bound: the acceptance figures of the simulated arena."""
from __future__ import annotations

import dataclasses

import pytest

from uwbloc.recording import load_ranges, load_truth
from uwbloc.replay import run_replay
from uwbloc.scenario import load_scenario
from uwbloc.sim.arena import AnchorFailure
from uwbloc.sim_session import SimSession


def scenario(duration: float, **radio):  # type: ignore[no-untyped-def]
    sc = load_scenario("ideal")
    arena = dataclasses.replace(sc.arena, radio=dataclasses.replace(sc.arena.radio, **radio))
    return dataclasses.replace(sc, arena=arena, duration_s=duration)


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("rec")
    session = SimSession(scenario(20.0), out=out)
    return session.run(), out


def test_default_scenario_accuracy_rate_and_bound(default_run) -> None:  # type: ignore[no-untyped-def]
    m, _ = default_run
    r = m["rmse_m"]
    assert r["3d"] <= 0.06
    assert r["z"] <= 1.5 * m["rmse_xy_per_axis_m"]
    assert m["update_rate_hz"] >= 60
    # filtering many polls beats the single-fix bound, but not by orders of magnitude
    assert 0.2 * m["crlb_rmse_m"]["3d"] < r["3d"] < 1.5 * m["crlb_rmse_m"]["3d"]
    assert m["latency_ms"]["p99"] < 30
    for a in m["anchors"].values():
        assert 0.7 < a["success_rate"] < 0.9  # 5% frame loss, 4 frames per ranging


def test_clean_flight_is_exact_to_a_centimetre_over_a_minute() -> None:
    m = SimSession(scenario(60.0, range_noise_m=0.0, outlier_prob=0.0, loss_prob=0.0)).run()
    assert m["rmse_m"]["3d"] < 0.01 and m["max_m"] < 0.01


def test_dead_anchor_is_named_within_a_second_and_poses_keep_coming() -> None:
    sc = scenario(16.0)
    sc = dataclasses.replace(sc, arena=dataclasses.replace(sc.arena, anchor_failures=(AnchorFailure(3, 10.0, 99.0),)))
    session = SimSession(sc)
    m = session.run()
    dead = [e for e in m["events"] if e["anchor"] == 3 and e["t_s"] >= 10.0]
    assert dead and dead[0]["t_s"] <= 11.0 and "anchor 3" in dead[0]["message"]
    late = [t for t in session.record.t if t > 10.0]
    assert len(late) > 60 * 5  # >= 60 poses per second after the failure
    assert m["rmse_m"]["3d"] < 0.08


def test_replay_of_a_recording_matches_the_live_run(tmp_path) -> None:  # type: ignore[no-untyped-def]
    # Compared with a host told its radios are calibrated: the per-anchor bias states are barely
    # observable in this room and wander with the phase of the polls against the rangings (one
    # recording replayed at phases 3 ms apart: z RMSE 2.8-5.8 cm), which no replay can match.
    sc = scenario(12.0)
    ekf = dataclasses.replace(sc.host.localizer.ekf, anchor_bias_std_m=0.0, anchor_bias_drift_std_m=0.0)
    host = dataclasses.replace(sc.host, localizer=dataclasses.replace(sc.host.localizer, ekf=ekf))
    out = tmp_path / "rec"
    m = SimSession(dataclasses.replace(sc, host=host), out=out).run()
    log = load_ranges(out / "ranges.csv", sc.anchors.ids)
    truth = load_truth(out / "truth.csv").at
    r = run_replay(sc.anchors, log, host, tmp_path / "estimates.csv", truth)
    assert r["rmse_m"]["3d"] == pytest.approx(m["rmse_m"]["3d"], rel=0.10)
    assert (tmp_path / "estimates.csv").read_text().startswith("t_ms,x_m,y_m,z_m\n")


def test_recording_files_are_complete(default_run) -> None:  # type: ignore[no-untyped-def]
    from uwbloc.recording import COLUMNS
    _, out = default_run
    for name, cols in COLUMNS.items():
        lines = (out / name).read_text().splitlines()
        assert lines[0] == ",".join(cols)
        if name != "events.csv":
            assert len(lines) > 100, name
    assert (out / "meta.json").exists() and (out / "metrics.json").exists() and (out / "anchors.yaml").exists()
