"""The whole host pipeline on synthetic flights, scored against truth and the CRLB."""
from __future__ import annotations

import math

import numpy as np
import pytest

from uwbloc.anchors import AnchorFileError, AnchorSet
from uwbloc.estimate.config import ConfigError, LocalizerConfig
from uwbloc.estimate.crlb import crlb_rmse
from uwbloc.estimate.localizer import Localizer
from uwbloc.estimate.types import FRESH, VALID, BatchError, RangeBatch
from uwbloc.metrics import ErrorStats

from uwbloc.bench.synthetic import SimConfig, room_anchors, run, simulate


def score(host: dict, sim: SimConfig | None = None, anchors: AnchorSet | None = None):  # noqa: ANN201
    flight = simulate(sim or SimConfig(), anchors)
    loc = Localizer(LocalizerConfig.from_mapping(host), flight.anchors)
    est, tru, statuses = run(loc, flight)
    return ErrorStats.from_arrays(est, tru), statuses, loc, flight


@pytest.fixture(scope="module")
def default_run():  # noqa: ANN201
    return score({})


def settled(statuses: list[str], seconds: float = 2.0) -> list[str]:
    """The statuses after the first seconds: until the anchors' biases are learnt, the honest
    uncertainty of a fresh track is above degraded_std_m."""
    return statuses[int(seconds / 0.015):]


def test_default_method_accuracy(default_run) -> None:  # noqa: ANN001
    stats, statuses, loc, flight = default_run
    assert loc.config.method == "ekf"
    assert stats.rmse_3d <= 0.06, stats
    assert stats.rmse_z <= 1.5 * stats.rmse_xy_per_axis, stats
    assert statuses[0] == "init" and set(settled(statuses)) == {"ok"}
    # filtering over polls beats the single-fix bound of this path (reported, not a violation)
    bound = crlb_rmse(flight.anchors, flight.truth_at(np.arange(1.0, 20.0, 0.05)), 0.05)
    assert stats.rmse_3d < 0.75 * bound.rmse_3d, (stats.rmse_3d, bound.rmse_3d)
    assert np.linalg.norm(stats.mean_error) < 0.015  # no systematic offset (the bias states leave ~1 cm)


@pytest.mark.parametrize("method", ["ekf", "solver"])
def test_clean_data_is_exact_to_a_centimetre(method: str) -> None:
    stats, statuses, _, _ = score({"method": method}, SimConfig.clean())
    assert stats.max_3d < 0.01, stats
    assert set(statuses) <= {"init", "ok", "degraded"} and set(settled(statuses, 4.0)) == {"ok"}


def test_seed_method_is_selectable_and_works() -> None:
    stats, statuses, loc, flight = score({"method": "seed"})
    assert loc.config.resolved_solver().residual == "squared" and loc.config.correction_on()
    assert stats.rmse_3d <= 0.09, stats  # static filters lag a moving tag; looser bound
    assert set(statuses) == {"ok"}
    tr = loc.trace
    assert tr is not None and tr.raw_m.shape == tr.corrected_m.shape == tr.filtered_m.shape == (6,)
    # the distance KF smooths: filtered differs from corrected, but stays close
    assert np.any(np.abs(tr.filtered_m - tr.corrected_m) > 1e-4)
    assert np.all(np.abs(tr.filtered_m - tr.corrected_m) < 0.3)
    # clean data: only the filters' lag remains
    clean, _, _, _ = score({"method": "seed"}, SimConfig.clean())
    assert clean.rmse_3d < 0.04


def test_common_offset_is_recovered() -> None:
    stats, _, loc, _ = score({}, SimConfig(common_bias_m=0.20))
    assert loc.ekf.offset_m == pytest.approx(0.20, abs=0.02)
    assert stats.rmse_3d <= 0.06
    # without the offset (and the per-anchor biases, which would absorb it) the fix is dragged
    without, _, _, _ = score({"ekf": {"estimate_offset": False, "anchor_bias_std_m": 0.0}},
                             SimConfig(common_bias_m=0.20))
    assert without.rmse_3d > 3 * stats.rmse_3d


def test_calibrated_per_anchor_offsets_are_subtracted() -> None:
    bias = {1: 0.15, 2: -0.10, 3: 0.25, 4: 0.05, 5: -0.20, 6: 0.10}
    plain = {"estimate_offset": False, "anchor_bias_std_m": 0.0}
    raw, _, _, _ = score({"ekf": plain}, SimConfig(anchor_bias_m=bias))
    cal, _, _, _ = score({"ekf": plain, "anchor_offsets_m": bias}, SimConfig(anchor_bias_m=bias))
    assert cal.rmse_3d <= 0.06 and raw.rmse_3d > 2 * cal.rmse_3d


@pytest.mark.parametrize("sim", [SimConfig(onboard_threshold_m=0.15), SimConfig(dead={3: (5.0, 9.0)}),
                                 SimConfig(failure_rate=0.3, seed=4)], ids=["onboard-eq5.2", "dead-anchor", "30%-loss"])
def test_default_method_under_harder_conditions(sim: SimConfig) -> None:
    stats, statuses, _, _ = score({}, sim)
    # the per-anchor bias states cost accuracy where there are no biases, most with few readings
    assert stats.rmse_3d <= (0.09 if sim.failure_rate > 0.2 else 0.065), stats
    late = settled(statuses)
    assert late.count("ok") >= len(late) - 5


def test_constant_acceleration_model_and_2d_mode() -> None:
    ca, _, _, _ = score({"ekf": {"model": "ca", "accel_noise": 30.0}})
    assert ca.rmse_3d <= 0.06
    flat, statuses, loc, _ = score({"solve_z": False, "fixed_z_m": 1.0})
    assert flat.rmse_z == 0.0 and flat.rmse_3d <= 0.05
    sol2d, _, _, _ = score({"method": "solver", "solve_z": False, "fixed_z_m": 1.0})
    assert sol2d.rmse_3d <= 0.08


def test_latency_compensation_predicts_to_the_output_time() -> None:
    flight = simulate(SimConfig(duration_s=8.0))
    lead = 0.05
    ahead = Localizer(LocalizerConfig.from_mapping({"predict_ahead_s": lead}), flight.anchors)
    plain = Localizer(LocalizerConfig(), flight.anchors)
    err_ahead, err_plain = [], []
    for b in flight.batches:
        ea, ep = ahead.update(b), plain.update(b)
        if b.t < 1.0:
            continue
        assert ea.t == pytest.approx(b.t + lead) and ep.t == pytest.approx(b.t)
        target = flight.truth_at(b.t + lead)  # where the vehicle is when the pose is used
        err_ahead.append(np.linalg.norm(ea.position - target))
        err_plain.append(np.linalg.norm(ep.position - target))
    rms_ahead = math.sqrt(np.mean(np.square(err_ahead)))
    rms_plain = math.sqrt(np.mean(np.square(err_plain)))
    # ranging-only velocity is noisy (~0.4 m/s RMS at the default accel_noise), so predicting
    # 50 ms ahead wins back only part of the ~5 cm a 1 m/s tag moves meanwhile
    assert rms_ahead <= 0.07 and rms_ahead < 0.95 * rms_plain, (rms_ahead, rms_plain)


def test_coplanar_anchors() -> None:
    flat = AnchorSet.from_mapping({1: (0, 0, 2.6), 2: (6, 0, 2.6), 3: (6, 6, 2.6), 4: (0, 6, 2.6), 5: (3, 0, 2.6),
                                   6: (3, 6, 2.6)})
    with pytest.raises(AnchorFileError, match="coplanar"):
        Localizer(LocalizerConfig(), flat)
    # seed 4.4: with z from one anchor, x, y are solved at the current z and z from anchor 5
    stats, statuses, _, _ = score({"method": "seed", "zfix": {"enabled": True, "anchor": 5, "side": "below"}},
                                  SimConfig(), flat)
    assert stats.rmse_3d <= 0.15 and abs(stats.mean_error[2]) < 0.05, stats
    with pytest.raises(ConfigError, match=r"^host\.zfix\.anchor: anchor 9 is not in the anchors file$"):
        Localizer(LocalizerConfig.from_mapping({"method": "seed", "zfix": {"enabled": True, "anchor": 9}}), flat)


def test_zfix_on_good_anchors_keeps_accuracy() -> None:
    stats, _, _, _ = score({"method": "solver", "zfix": {"enabled": True, "anchor": 5}})
    assert stats.rmse_3d <= 0.10


def _batch(t: float, ids: list[int], d: list[float], flags: list[int]) -> RangeBatch:
    n = len(ids)
    return RangeBatch(t, np.array(ids), np.array(d, dtype=float), np.array(flags), np.full(n, t - 0.003), False)


def test_bad_batches_and_no_data() -> None:
    anchors = room_anchors()
    loc = Localizer(LocalizerConfig(), anchors)
    with pytest.raises(BatchError, match=r"batch names anchor 9, which is not in the anchors file"):
        loc.update(_batch(0.0, [1, 9], [1.0, 2.0], [3, 3]))
    with pytest.raises(BatchError, match="differ in length"):
        loc.update(RangeBatch(0.0, np.array([1, 2]), np.array([1.0]), np.array([3, 3]), np.zeros(2), False))
    # nothing valid yet: nothing to say
    assert loc.update(_batch(0.0, [1, 2, 3, 4, 5, 6], [0.0] * 6, [0] * 6)) is None
    # three anchors cannot fix a 3D position (plus offset): still nothing, no crash
    p = np.array([3.0, 3.0, 1.0])
    d = np.linalg.norm(p - anchors.positions, axis=1).tolist()
    f = VALID | FRESH
    assert loc.update(_batch(0.015, [1, 2, 3, 4, 5, 6], d[:3] + [0, 0, 0], [f, f, f, 0, 0, 0])) is None
    # the first fix takes each anchor's median over 0.2 s of readings
    est = None
    for k in range(2, 20):
        est = loc.update(_batch(0.015 * k, [1, 2, 3, 4, 5, 6], d, [f] * 6))
        if est is not None:
            break
    assert est is not None and est.status == "init" and 0.17 < est.t < 0.25
    np.testing.assert_allclose(est.position, p, atol=0.01)
    # the batch order need not be the anchor file's; the track proves itself before it is ok
    est = loc.update(_batch(est.t + 0.015, [6, 5, 4, 3, 2, 1], d[::-1], [f] * 6))
    assert est.status == "init" and np.all(est.used)
    np.testing.assert_allclose(est.position, p, atol=0.01)
    np.testing.assert_allclose(est.residuals_m, 0.0, atol=0.01)


def test_degenerate_subset_is_reported_by_the_localizer() -> None:
    # 5 anchors of which the 4 that answer are coplanar (all at z = 0.2): no 3D fix from them
    anchors = AnchorSet.from_mapping({1: (0, 0, 0.2), 2: (6, 0, 0.2), 3: (6, 6, 0.2), 4: (0, 6, 0.2), 5: (3, 3, 2.9)})
    loc = Localizer(LocalizerConfig.from_mapping({"ekf": {"estimate_offset": False}}), anchors)
    p = np.array([2.0, 2.5, 1.0])
    d = np.linalg.norm(p - anchors.positions, axis=1).tolist()
    f = VALID | FRESH
    est = None
    for k in range(20):  # the first fix gathers 0.2 s of readings
        est = est or loc.update(_batch(0.015 * k, [1, 2, 3, 4, 5], d[:4] + [0.0], [f, f, f, f, 0]))
    assert est is not None and est.status == "degenerate" and np.all(np.isfinite(est.position))


def test_track_is_lost_and_restarted_after_an_outage() -> None:
    sim = SimConfig(duration_s=8.0, dead={a: (3.0, 4.5) for a in range(1, 7)})
    flight = simulate(sim)
    loc = Localizer(LocalizerConfig(), flight.anchors)
    out = [(b.t, loc.update(b)) for b in flight.batches]
    during = [e.status for t, e in out if 3.2 < t < 4.4]
    assert set(during) <= {"coasting", "uncertain"} and "uncertain" in during
    after = [e for t, e in out if t > 5.0]
    assert any(e.status == "init" for t, e in out if 4.5 < t < 5.0)
    err = [np.linalg.norm(e.position - flight.truth_at(e.t)) for e in after]
    assert math.sqrt(np.mean(np.square(err))) < 0.06


def test_a_known_take_off_pad_starts_the_track_there_but_only_if_the_readings_agree() -> None:
    flight = simulate(SimConfig(duration_s=3.0))
    start = flight.truth_at(0.1)
    for pad, used in ((start + [0.02, -0.01, 0.0], True), (start + [0.6, 0.0, 0.0], False)):
        loc = Localizer(LocalizerConfig.from_mapping({"start_position_m": pad.tolist(), "start_hold_s": 0.3}),
                        flight.anchors)
        first = next(e for e in (loc.update(b) for b in flight.batches) if e is not None)
        assert first.status == "init"
        if used:  # the track starts on the pad, known to 3 cm
            np.testing.assert_allclose(first.position, pad, atol=0.03)
        else:  # a pad 0.6 m away from where the readings put it is refused
            assert np.linalg.norm(first.position - pad) > 0.4 and loc._pad() is None


def test_the_anchors_own_position_error_is_in_the_covariance() -> None:
    """An anchors file off by 25 cm on two anchors, told how well it is known
    (anchor_position_std_m): the poses' covariance grows by what the geometry passes on as the
    directions to the anchors turn away from where the biases were learnt (here the bias states
    absorb most of it, so the truth stays inside either way); the configured std is checked."""
    flight = simulate(SimConfig())
    wrong = flight.anchors.positions.copy()
    wrong[1] += (0.25, 0.0, 0.0)
    wrong[3] += (0.0, -0.25, 0.1)
    anchors = AnchorSet(flight.anchors.ids, wrong)

    def uncertainty(host: dict) -> tuple[float, float]:
        loc = Localizer(LocalizerConfig.from_mapping(host), anchors)
        inside, std = [], []
        for b in flight.batches:
            e = loc.update(b)
            if e is None or b.t < 2.0 or e.covariance is None:
                continue
            err = e.position - flight.truth_at(e.t)
            inside.append(float(err @ np.linalg.solve(e.covariance, err)) <= 7.8147)
            std.append(math.sqrt(float(np.trace(e.covariance))))
        return float(np.mean(inside)), float(np.median(std))

    told_cov, told_std = uncertainty({"anchor_position_std_m": {a: (0.2, 0.2, 0.2) for a in anchors.ids}})
    untold_cov, untold_std = uncertainty({})
    assert told_cov >= 0.95 and told_std > untold_std + 0.03, (told_cov, told_std, untold_cov, untold_std)
    with pytest.raises(ConfigError, match="anchor_position_std_m.2"):
        LocalizerConfig.from_mapping({"anchor_position_std_m": {2: [0.1, -0.1, 0.1]}})


def test_readings_that_never_agree_are_tried_ten_times_a_second_not_every_poll() -> None:
    """Without a track, a robust fix costs milliseconds: one the readings refused waits 0.1 s
    before the next try (the readings keep being gathered), so acquiring holds a core's share
    below what every 15 ms poll would take; readings that agree then start the track."""
    anchors = room_anchors()
    loc = Localizer(LocalizerConfig(), anchors)
    tries = []
    fix = loc._robust_fix
    loc._robust_fix = lambda *a, **k: tries.append(1) or fix(*a, **k)  # type: ignore[method-assign]
    f = VALID | FRESH
    t = 0.0
    for _ in range(int(2.0 / 0.015)):  # 2 s of readings no point agrees with: 0.3 m to anchors metres apart
        t += 0.015
        assert loc.update(_batch(t, [1, 2, 3, 4, 5, 6], [0.3] * 6, [f] * 6)) is None
    assert 10 <= len(tries) <= 21, len(tries)
    p = np.array([3.0, 3.0, 1.0])
    d = np.linalg.norm(p - anchors.positions, axis=1).tolist()
    est = None
    for _ in range(40):
        t += 0.015
        est = est or loc.update(_batch(t, [1, 2, 3, 4, 5, 6], d, [f] * 6))
    assert est is not None
    np.testing.assert_allclose(est.position, p, atol=0.05)
