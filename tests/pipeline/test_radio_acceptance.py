"""Acceptance figures of the real-radio work, flown as a user flies them: through the
whole host pipeline, scored against the simulator's truth. CI-sized (a few seeds, short flights);
the full sweeps are commands (docs/simulation.md, "Measured"), e.g.

    uwbloc sim --scenario ideal --set radio.outlier_prob=0.3 --set radio.outlier_bias_m=1.0 --seeds 1-10
"""
from __future__ import annotations

import copy
from typing import Any

import pytest

from uwbloc.scenario import default_mapping, parse_scenario, set_key
from uwbloc.sim_session import SimSession


def fly(scenario: str, seed: int = 1, duration: float | None = None, *sets: str) -> tuple[dict[str, Any], SimSession]:
    data = copy.deepcopy(default_mapping(scenario))
    data["seed"] = seed
    if duration is not None:
        data["duration_s"] = duration
    for s in sets:
        set_key(data, s)
    session = SimSession(parse_scenario(data, scenario))
    return session.run(), session


@pytest.fixture(scope="module")
def realistic() -> tuple[dict[str, Any], SimSession]:
    return fly("default")


def test_realistic_default_on_self_localized_anchors(realistic) -> None:  # type: ignore[no-untyped-def]
    m, session = realistic
    setup = m["setup"]
    assert setup["anchors"] == "calibrate" and setup["anchor_rms_m"] > 0.05  # real self-localization errors
    assert session.host_anchors is not session.scenario.anchors
    assert m["rmse_m"]["3d"] <= 0.25, m["rmse_m"]  # what this build reaches (seeds 1-10: 10.6-21.5 cm)
    # the yaw offset is measured on the take-off segment, not told
    assert session.scenario.host.attitude.yaw_offset_deg == 0.0
    assert abs(setup["yaw"]["error_deg"]) < 4.0  # a 1 m track with centimetres of error: +-3.3 deg over seeds 1-6


@pytest.mark.xfail(strict=True, reason="not reached: seed 1 gives 16.5 cm (seeds 1-10: 14.0 cm mean; "
                                        "docs/simulation.md)")
def test_realistic_default_meets_the_issue_target(realistic) -> None:  # type: ignore[no-untyped-def]
    m, _ = realistic
    assert m["rmse_m"]["3d"] <= 0.12 and m["ok"]["over_limit"] == 0


@pytest.mark.xfail(strict=True, reason="not reached: seed 1 gives 0.83 (seeds 1-10: 0.45-0.99; the anchors' "
                                        "position std is in the covariance, NLOS on three floor anchors at once is "
                                        "not; docs/simulation.md)")
def test_realistic_default_coverage_is_honest(realistic) -> None:  # type: ignore[no-untyped-def]
    m, _ = realistic
    assert 0.90 <= m["coverage_95"] <= 0.98


def test_ideal_without_noise_with_20ppm_clocks_stays_under_a_centimetre() -> None:
    m, _ = fly("ideal", 1, 60.0, "radio.range_noise_m=0", "radio.outlier_prob=0", "radio.loss_prob=0",
               "radio.clock_drift_ppm=20")
    assert m["rmse_m"]["3d"] < 0.01 and m["max_m"] < 0.02, m["rmse_m"]


CHANGES = {
    "dead": ("radio.anchor_failures=[{id: 3, from_s: 12.0, to_s: 99.0}]", 3),
    "moved-away": ("radio.anchor_changes=[{id: 4, at_s: 12.0, move_m: [0.5, 0.0, 0.0]}]", 4),
    "moved-closer": ("radio.anchor_changes=[{id: 2, at_s: 12.0, move_m: [0.35, -0.35, 0.0]}]", 2),
    "biased": ("radio.anchor_changes=[{id: 4, at_s: 12.0, bias_m: 0.3}]", 4),
}


@pytest.fixture(scope="module", params=list(CHANGES))
def changed(request) -> tuple[str, int, dict[str, Any]]:  # type: ignore[no-untyped-def]
    """The realistic room, seed 1, with one anchor changed at 12 s, unannounced."""
    change, anchor = CHANGES[request.param]
    return request.param, anchor, fly("default", 1, 16.0, change)[0]


def test_a_bad_anchor_is_named_within_two_seconds(changed) -> None:  # type: ignore[no-untyped-def]
    """In the realistic room, unannounced; the anchors' own NLOS episodes before 12 s are named
    too, so only events from the change on count."""
    _, anchor, m = changed
    named = [e for e in m["events"] if e["anchor"] == anchor and e["kind"] != "recovered" and 12.0 <= e["t_s"]]
    assert named and named[0]["t_s"] <= 14.0 and f"anchor {anchor}" in named[0]["message"], m["events"]


def test_a_bad_anchor_passes_no_false_ok(changed) -> None:  # type: ignore[no-untyped-def]
    _, _, m = changed
    assert m["ok"]["over_limit"] == 0


@pytest.mark.parametrize("seed", [1, 2, 3, 5])
def test_nlos_bursts_neither_drag_the_track_nor_pass_as_ok(seed: int) -> None:
    """With outlier_prob 0.3 and 1 m the old common-offset EKF locked on 3.7 m away.
    Seed 5: NLOS taught the biases too long in the first second, and every restart took them as
    known (61 cm RMSE) until a restart for readings far too short forgot them."""
    m, _ = fly("ideal", seed, 20.0, "radio.outlier_prob=0.3", "radio.outlier_bias_m=1.0")
    assert m["rmse_m"]["3d"] <= 0.15 and m["ok"]["over_limit"] == 0, (m["rmse_m"], m["ok"])


@pytest.mark.xfail(strict=True, reason="not reached: with every link blocked 30 % of the time (episodes of "
                                        "seconds), 3 of 6 anchors are often blocked at once")
def test_markov_nlos_bursts() -> None:
    m, _ = fly("ideal", 1, 20.0, "radio.nlos.share=0.3", "radio.nlos.extra_m=[1.0, 1.0]")
    assert m["rmse_m"]["3d"] <= 0.15 and m["ok"]["over_limit"] == 0


def test_heavy_frame_loss_gives_poor_poses_but_no_false_ok() -> None:
    """At 60 % frame loss 2.6 % of rangings succeed (four frames each): at the deck's timings
    under one good reading per anchor a second, too few for a first fix; no pose is better than
    a false one."""
    m, _ = fly("ideal", 1, 15.0, "radio.loss_prob=0.6")
    assert m.get("ok", {"over_limit": 0})["over_limit"] == 0
    assert m["status"].get("ok", 0) <= 0.1 * m["poses"]


def test_a_misconfigured_noise_cannot_make_a_pose_ok() -> None:
    """range_std_m 1 mm against 5 cm of real noise: no pose the data cannot support is ok."""
    m, _ = fly("ideal", 1, 15.0, "host.range_std_m=0.001")
    ok = m["ok"]
    assert ok["poses"] == 0 or ok["coverage_95"] >= 0.9, ok
