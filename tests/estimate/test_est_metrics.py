"""Error statistics against truth: numbers on hand-made arrays and the JSON shape."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from uwbloc.metrics import ErrorStats, ranging_stats


def test_error_stats_numbers() -> None:
    truth = np.zeros((4, 3))
    est = np.array([[0.1, 0, 0], [-0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.4]])
    s = ErrorStats.from_arrays(est, truth)
    assert s.rmse_x == pytest.approx(math.sqrt(0.02 / 4))
    assert s.rmse_y == pytest.approx(0.1)
    assert s.rmse_z == pytest.approx(0.2)
    assert s.rmse_3d == pytest.approx(math.sqrt((0.01 + 0.01 + 0.04 + 0.16) / 4))
    assert s.max_3d == pytest.approx(0.4)
    assert s.p95_3d == pytest.approx(np.percentile([0.1, 0.1, 0.2, 0.4], 95))
    assert s.mean_error == pytest.approx((0.0, 0.05, 0.1))  # estimate - truth
    assert s.rmse_xy_per_axis == pytest.approx(math.sqrt((s.rmse_x**2 + s.rmse_y**2) / 2))
    d = json.loads(json.dumps(s.to_dict()))
    assert set(d["rmse_m"]) == {"x", "y", "z", "3d"}
    assert {"p95_m", "max_m", "mean_error_m", "count"} <= set(d)


def test_error_stats_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="differ in shape"):
        ErrorStats.from_arrays(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="no estimates"):
        ErrorStats.from_arrays(np.zeros((0, 3)), np.zeros((0, 3)))
    with pytest.raises(ValueError, match="NaN"):
        ErrorStats.from_arrays(np.full((1, 3), np.nan), np.zeros((1, 3)))


def test_ranging_stats() -> None:
    flags = np.array([[2, 4], [2, 2], [2, 4], [2, 2]])
    true = np.full((4, 2), 3.0)
    meas = np.array([[3.1, 9.0], [3.1, 3.5], [3.1, 9.0], [3.1, 3.5]])
    stats = ranging_stats([1, 2], meas, true, flags, outlier_m=0.3)
    assert stats[0].readings == 4 and stats[0].bias_m == pytest.approx(0.1) and stats[0].failure_share == 0
    assert stats[1].readings == 2 and stats[1].failure_share == 0.5 and stats[1].outlier_share == 1.0
    assert stats[1].anchor_id == 2 and stats[1].bias_m == pytest.approx(0.5)
