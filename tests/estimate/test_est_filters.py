"""Eq. 5.2 correction, the distance KF (eq. 2.16-2.17), z from one anchor, position filters."""
from __future__ import annotations

import math

import numpy as np
import pytest

from uwbloc.estimate.config import CorrectionConfig, DistanceFilterConfig, PositionFilterConfig
from uwbloc.estimate.correction import ThresholdCorrection
from uwbloc.estimate.distance_filter import DistanceFilter
from uwbloc.estimate.position_filter import CvPositionFilter, StaticPositionFilter
from uwbloc.estimate.types import CORRECTED, FRESH, REPLACED, VALID
from uwbloc.estimate.zfix import z_from_anchor

F = VALID | FRESH


def test_eq_5_2_limits_jumps_only() -> None:
    c = ThresholdCorrection(3, CorrectionConfig(threshold_m=0.2, rho=0.25))
    first = c.apply(np.array([3.0, 4.0, 5.0]), np.array([F, F, F]), onboard=False)
    np.testing.assert_allclose(first, [3.0, 4.0, 5.0])  # nothing to compare with yet
    out = c.apply(np.array([3.1, 4.6, 4.5]), np.array([F, F, F]), onboard=False)
    # +0.1 passes; +0.6 -> 4 + 0.25 * 0.6; -0.5 -> 5 - 0.25 * 0.5
    np.testing.assert_allclose(out, [3.1, 4.15, 4.875])
    np.testing.assert_array_equal(c.applied, [False, True, True])
    # the corrected value is the next reference (seed: d_{i,t-1} is the previous corrected one)
    out = c.apply(np.array([3.1, 4.6, 4.875]), np.array([F, F, F]), onboard=False)
    np.testing.assert_allclose(out, [3.1, 4.15 + 0.25 * 0.45, 4.875])


def test_eq_5_2_skips_held_onboard_and_flagged_readings() -> None:
    c = ThresholdCorrection(3, CorrectionConfig(threshold_m=0.2, rho=0.5))
    c.apply(np.array([3.0, 4.0, 5.0]), np.array([F, F, F]), onboard=False)
    # a held value (not fresh) passes unchanged and is not a new reference
    held = c.apply(np.array([9.0, 4.0, 5.0]), np.array([VALID | REPLACED, F, F]), onboard=False)
    assert held[0] == 9.0 and c.prev[0] == 3.0
    # the firmware already corrected this one (CORRECTED flag): not corrected twice
    flagged = c.apply(np.array([3.0, 5.0, 5.0]), np.array([F, F | CORRECTED, F]), onboard=False)
    assert flagged[1] == 5.0
    # the firmware runs eq. 5.2 (non-zero threshold): the host leaves everything alone
    on = c.apply(np.array([4.0, 5.0, 9.0]), np.array([F, F, F]), onboard=True)
    np.testing.assert_allclose(on, [4.0, 5.0, 9.0])


def test_distance_filter_matches_scalar_kalman_and_updates_only_fresh() -> None:
    w, v = 1e-3, 2.5e-3
    f = DistanceFilter(2, DistanceFilterConfig(w=w, v=v))
    rng = np.random.default_rng(0)
    x_ref, p_ref = None, None
    for k in range(50):
        z = 3.0 + rng.normal(0, 0.05)
        fresh = np.array([True, k % 2 == 0])
        out = f.update(np.array([z, z]), fresh)
        if x_ref is None:
            x_ref, p_ref = z, v
        else:
            p_pred = p_ref + w
            gain = p_pred / (p_pred + v)
            x_ref += gain * (z - x_ref)
            p_ref = (1 - gain) * p_pred
        assert out[0] == pytest.approx(x_ref, abs=1e-12)
    # steady-state variance solves P^2 + w P - w v = 0 (posterior form)
    p_ss = (-w + math.sqrt(w * w + 4 * w * v)) / 2
    assert f.p[0] == pytest.approx(p_ss, rel=1e-3)
    # the second anchor saw only half the readings: larger variance, state held in between
    assert f.p[1] > f.p[0]
    held = f.x[1]
    f.update(np.array([3.0, 99.0]), np.array([True, False]))
    assert f.x[1] == held


def test_z_from_one_anchor() -> None:
    anchor = (3.0, 3.0, 2.9)
    # tag at (4, 3, 1.0): dxy = 1, dz = 1.9
    d = math.hypot(1.0, 1.9)
    below = z_from_anchor((4.0, 3.0), anchor, d, "below")
    above = z_from_anchor((4.0, 3.0), anchor, d, "above")
    assert below.valid and below.z == pytest.approx(1.0)
    assert above.valid and above.z == pytest.approx(4.8)
    # range a little shorter than the horizontal distance (noise, tag level with the anchor)
    near = z_from_anchor((4.0, 3.0), anchor, 0.95, "below", tolerance_m=0.1)
    assert near.valid and near.clamped and near.z == anchor[2]
    # far shorter: inconsistent; keep the fallback, say so, never NaN
    bad = z_from_anchor((5.0, 3.0), anchor, 1.0, "below", tolerance_m=0.1, fallback=1.23)
    assert not bad.valid and bad.z == 1.23
    assert math.isfinite(z_from_anchor((5.0, 3.0), anchor, float("nan"), "below").z)
    with pytest.raises(ValueError, match="below.*above"):
        z_from_anchor((0, 0), anchor, 1.0, "under")


def test_static_position_filter_is_seed_eq_2_18() -> None:
    f = StaticPositionFilter(PositionFilterConfig(w=1e-3, v=4e-3))
    rng = np.random.default_rng(1)
    truth = np.array([1.0, 2.0, 1.0])
    outs = [f.update(truth + rng.normal(0, 0.063, 3), 0.0) for _ in range(400)]
    err = np.array(outs[100:]) - truth
    # steady-state gain K; a static filter reduces the noise std by sqrt(K / (2 - K))
    p_pred = (1e-3 + math.sqrt(1e-6 + 4 * 1e-3 * 4e-3)) / 2
    k = p_pred / (p_pred + 4e-3)
    expected = 0.063 * math.sqrt(k / (2 - k))
    assert np.std(err) == pytest.approx(expected, rel=0.15)


def test_cv_position_filter_tracks_constant_velocity_without_lag() -> None:
    f = CvPositionFilter(PositionFilterConfig(accel_noise=1.0, v=1e-4))
    v = np.array([1.0, -0.5, 0.0])
    for k in range(300):
        t = 0.015 * k
        f.update(np.array([0.0, 1.0, 1.0]) + v * t, t)
    np.testing.assert_allclose(f.v, v, atol=1e-3)
    pos, vel = f.predict(0.015 * 299 + 0.1)
    np.testing.assert_allclose(pos, np.array([0.0, 1.0, 1.0]) + v * (0.015 * 299 + 0.1), atol=1e-3)
    # a static filter on the same ramp lags by a steady amount
    s = StaticPositionFilter(PositionFilterConfig(w=1e-3, v=1e-4))
    for k in range(300):
        out = s.update(np.array([0.0, 1.0, 1.0]) + v * 0.015 * k, 0.0)
    assert np.linalg.norm(out - (np.array([0.0, 1.0, 1.0]) + v * 0.015 * 299)) > 1e-3
