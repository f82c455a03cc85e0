"""The TDoA EKF's C kernel (core/tekf_glue.c) against the textbook: with its robust rules off,
one batch update is the Kalman update with the pairs' correlated covariance; with them on, an
anchor whose packets all arrive late loses its pairs, and the prediction is F P F' + Q."""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from uwbloc.estimate.tdoa import noise_covariance, predict
from uwbloc.estimate.tdoa_config import TdoaConfig
from uwbloc.estimate.tdoa_ekf import TdoaEkf

ANCHORS = np.array([[0, 0, 0.2], [0, 6, 0.2], [6, 0, 0.2], [6, 6, 0.2], [0, 0, 2.8], [0, 6, 2.8], [6, 0, 2.8],
                    [6, 6, 2.8]], dtype=float)
RING_A = np.array([0, 1, 2, 3, 4, 5, 6, 0])
RING_B = np.array([1, 2, 3, 4, 5, 6, 7, 7])
ALL_A, ALL_B = (np.array(v) for v in zip(*itertools.combinations(range(8), 2)))  # 28 pairs


@pytest.mark.parametrize("ring_a, ring_b", [(RING_A, RING_B), (ALL_A, ALL_B)], ids=["ring", "all 28 pairs"])
def test_prediction_and_plain_update_are_the_textbook_kalman_filter(ring_a: np.ndarray, ring_b: np.ndarray) -> None:
    rng = np.random.default_rng(4)
    n = len(ring_a)
    cfg = TdoaConfig(nlos_sigma=0.0, gate_sigma=1e9, huber_k=0.0)
    ekf = TdoaEkf(ANCHORS, cfg)
    ekf.init(np.array([2.0, 3.0, 1.0]), np.eye(3) * 0.04, 0.0)
    x, p = ekf.x.copy(), ekf.p.copy()
    dt_pred = 0.015
    f = np.eye(6)
    f[:3, 3:] = np.eye(3) * dt_pred
    q = cfg.accel_noise * np.block([[np.eye(3) * dt_pred ** 3 / 3, np.eye(3) * dt_pred ** 2 / 2],
                                    [np.eye(3) * dt_pred ** 2 / 2, np.eye(3) * dt_pred]])
    x, p = f @ x, f @ p @ f.T + q
    t_meas = dt_pred - rng.uniform(0, 0.01, n)
    t_meas[0] = dt_pred  # the newest pair sets the filter's time
    z = rng.normal(0.0, 1.0, n)
    r = noise_covariance(ring_a, ring_b, rng.integers(1, 20, n), 0.15, 0.33)
    used, resid = ekf.update(ring_a, ring_b, z, t_meas, r)
    dt = t_meas - dt_pred
    at = x[:3] + dt[:, None] * x[3:]
    h, g = predict(at, ANCHORS[ring_a], ANCHORS[ring_b])
    hm = np.c_[g, g * dt[:, None]]
    k = p @ hm.T @ np.linalg.inv(hm @ p @ hm.T + r)
    x_ref = x + k @ (z - h)
    p_ref = (np.eye(6) - k @ hm) @ p
    assert used.all()
    np.testing.assert_allclose(ekf.x, x_ref, atol=1e-12)
    np.testing.assert_allclose(ekf.p, p_ref, atol=1e-12)
    h_after, _ = predict(ekf.x[:3] + dt[:, None] * ekf.x[3:], ANCHORS[ring_a], ANCHORS[ring_b])
    np.testing.assert_allclose(resid, z - h_after, atol=1e-12)


def test_an_anchor_whose_packets_all_arrive_late_loses_its_pairs() -> None:
    cfg = TdoaConfig()
    p_true = np.array([2.5, 3.5, 1.2])
    z, _ = predict(p_true, ANCHORS[RING_A], ANCHORS[RING_B])
    late = 4
    z = z + 0.6 * ((RING_B == late).astype(float) - (RING_A == late))  # anchor 4 blocked: +0.6 m
    r = noise_covariance(RING_A, RING_B, np.full(8, 10), 0.15, 0.33)
    for nlos_sigma, expect_dropped in ((3.0, True), (0.0, False)):
        ekf = TdoaEkf(ANCHORS, dataclasses.replace(cfg, nlos_sigma=nlos_sigma, gate_sigma=1e9, huber_k=0.0))
        ekf.init(p_true, np.eye(3) * 0.01, 0.0)
        used, _ = ekf.update(RING_A, RING_B, z, np.zeros(8), r)
        with_late = (RING_A == late) | (RING_B == late)
        assert used[~with_late].all()
        assert (not used[with_late].any()) if expect_dropped else used[with_late].all()
        if expect_dropped:
            assert np.linalg.norm(ekf.x[:3] - p_true) < 1e-9  # the rest agree with the truth exactly
