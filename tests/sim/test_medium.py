"""The simulated medium: measured statistics of the rangings the C engines produce match the
physics parameters they were given."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uwbloc.sim.arena import AnchorFailure, Arena
from uwbloc.sim.medium import RadioModel


def fly(scenario, seconds: float, **radio):  # type: ignore[no-untyped-def]
    cfg = dataclasses.replace(scenario.arena, radio=dataclasses.replace(scenario.arena.radio, **radio))
    arena = Arena(cfg)
    arena.run_until(seconds)
    return arena


def errors(arena: Arena) -> tuple[np.ndarray, np.ndarray]:
    """(ranging errors of good readings, failed flags) against the true distance."""
    cf, anchors = arena.crazyflie, arena.cfg.anchors
    pos = dict(zip(anchors.ids, anchors.positions))
    err, failed = [], []
    for r in cf.rangings:
        failed.append(r.distance_mm == 0)
        if r.distance_mm:
            err.append(r.distance_mm / 1000 - np.linalg.norm(cf.trajectory.position(r.t) - pos[r.anchor_id]))
    return np.asarray(err), np.asarray(failed)


def test_clean_medium_with_drifting_clocks_ranges_within_millimetres(default_scenario) -> None:  # type: ignore[no-untyped-def]
    arena = fly(default_scenario, 20.0, range_noise_m=0.0, outlier_prob=0.0, loss_prob=0.0, clock_drift_ppm=20.0)
    err, failed = errors(arena)
    assert not failed.any() and len(err) > 10_000  # 20 s crosses the 40-bit wrap once
    assert np.abs(err).max() < 0.01 and abs(err.mean()) < 0.002


def test_noise_outliers_and_loss_match_their_parameters(default_scenario) -> None:  # type: ignore[no-untyped-def]
    arena = fly(default_scenario, 20.0, range_noise_m=0.08, outlier_prob=0.05, outlier_bias_m=0.6, loss_prob=0.04)
    err, failed = errors(arena)
    inliers = err[np.abs(err) < 0.3]
    assert inliers.std() == pytest.approx(0.08, rel=0.1)
    share = np.mean(np.abs(err - 0.6) < 0.3)
    assert share == pytest.approx(0.05, abs=0.015)  # one draw per link and exchange
    assert failed.mean() == pytest.approx(1 - (1 - 0.04) ** 4, abs=0.02)  # 4 frames per ranging


def test_corrupted_frames_fail_their_fcs_and_the_ranging(default_scenario) -> None:  # type: ignore[no-untyped-def]
    arena = fly(default_scenario, 5.0, range_noise_m=0.0, outlier_prob=0.0, loss_prob=0.0, corrupt_prob=0.1)
    err, failed = errors(arena)
    assert failed.mean() == pytest.approx(1 - 0.9 ** 4, abs=0.05)
    assert np.abs(err).max() < 0.01  # no corrupted frame was taken as good


def test_uncalibrated_antenna_delays_bias_each_anchor(default_scenario) -> None:  # type: ignore[no-untyped-def]
    arena = fly(default_scenario, 5.0, range_noise_m=0.0, outlier_prob=0.0, loss_prob=0.0,
                antenna_delay_spread_ticks=60.0)
    cf, anchors = arena.crazyflie, arena.cfg.anchors
    pos = dict(zip(anchors.ids, anchors.positions))
    bias = {a: [] for a in anchors.ids}
    for r in cf.rangings:
        bias[r.anchor_id].append(r.distance_mm / 1000 - np.linalg.norm(cf.trajectory.position(r.t) - pos[r.anchor_id]))
    means = np.array([np.mean(v) for v in bias.values()])
    stds = np.array([np.std(v) for v in bias.values()])
    assert np.abs(means).max() > 0.05 and stds.max() < 0.005  # constant per anchor, not noise


def test_a_dead_anchor_stops_answering_and_comes_back(default_scenario) -> None:  # type: ignore[no-untyped-def]
    cfg = dataclasses.replace(default_scenario.arena, anchor_failures=(AnchorFailure(4, 1.0, 2.0),))
    arena = Arena(cfg)
    arena.run_until(3.0)
    r = [(x.t, x.distance_mm) for x in arena.crazyflie.rangings if x.anchor_id == 4]
    during = [mm for t, mm in r if 1.01 < t < 2.0]
    after = [mm for t, mm in r if t > 2.05]
    assert during and all(mm == 0 for mm in during)
    assert after and np.mean(np.array(after) > 0) > 0.7  # answering again, losses aside


def test_the_same_seed_gives_the_same_run(default_scenario) -> None:  # type: ignore[no-untyped-def]
    a = [(r.t, r.anchor_id, r.distance_mm) for r in fly(default_scenario, 1.0).crazyflie.rangings]
    b = [(r.t, r.anchor_id, r.distance_mm) for r in fly(default_scenario, 1.0).crazyflie.rangings]
    assert a == b and len(a) > 300
    c = Arena(dataclasses.replace(default_scenario.arena, seed=99))
    c.run_until(1.0)
    assert [(r.t, r.anchor_id, r.distance_mm) for r in c.crazyflie.rangings] != a


def test_two_tags_on_one_medium_collide(default_scenario) -> None:  # type: ignore[no-untyped-def]
    """A second tag ranging the same anchors without coordination: frames overlap, and the
    medium destroys both, as the seed predicts for several Crazyflies with TWR (ch. 6.1)."""
    from uwbloc.core.engines import RadioEvent, TagEngine, TagSettings
    from uwbloc.protocol import ADDR_TAG_BASE, PAN_ID
    from uwbloc.sim.clock import DeviceClock
    from uwbloc.sim.medium import RadioNode

    arena = Arena(default_scenario.arena)
    one = arena.medium.collisions
    node = RadioNode(arena.medium, "tag 2", ADDR_TAG_BASE + 1, PAN_ID, DeviceClock(5, 3.0), lambda t: (2.0, 2.0, 1.0),
                     16436.0, 16436.0)
    node.engine = TagEngine(node, TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE + 1, anchor_ids=(1, 2, 3),
                                              antenna_delay_ticks=2 * 16436, ranging_gap_us=0, follow_room=False))
    arena.medium.add(node)
    node.deliver(RadioEvent.INIT)
    arena.run_until(2.0)
    assert arena.medium.collisions > one + 10
    assert any(e.rangings > 0 and e.value_mm > 0 for e in node.engine.entries())  # still some good ones


def test_radio_model_documents_its_noise_scaling() -> None:
    m = RadioModel(range_noise_m=0.05)
    assert m.rx_jitter_ticks == pytest.approx(0.05 / (0.375 ** 0.5) / (299_702_547 / 63_897_600_000))
