"""Ground truth: one interpolation for recorded tracks (replay, plots, tune) and for the
simulator's 200 Hz motion-capture emulation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from uwbloc.truth import RATE_HZ, TruthCache, TruthTrack


def test_positions_between_samples_and_nothing_outside() -> None:
    track = TruthTrack([1.0, 2.0, 4.0], [[0, 0, 0], [1, 2, 3], [3, 2, 1]])
    np.testing.assert_allclose(track.position_at([1.5, 3.0]), [[0.5, 1, 1.5], [2, 2, 2]])
    assert np.isnan(track.position_at([0.9, 4.1])).all()
    assert track.at(2.0) == (1.0, 2.0, 3.0) and track.at(5.0) is None


def test_no_position_across_a_gap_longer_than_asked() -> None:
    # samples every 0.1 s, then a 1 s hole in the motion capture (a marker lost)
    track = TruthTrack([0.0, 0.1, 0.2, 1.2, 1.3], [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]])
    times = [0.05, 0.2, 0.7, 1.2, 1.25]
    assert np.isfinite(track.position_at(times)).all()  # no limit: a straight line through the hole
    gapped = track.position_at(times, max_gap_s=0.25)
    np.testing.assert_allclose(gapped[[0, 1, 3, 4], 0], [0.5, 2.0, 3.0, 3.5])  # samples at the edges stand
    assert np.isnan(gapped[2]).all()
    assert np.isnan(track.position_at([-0.1, 1.4], max_gap_s=0.25)).all()  # outside the track as before


def test_angles_go_the_short_way_round() -> None:
    track = TruthTrack([0.0, 1.0], [[0, 0, 0]] * 2, [[10, -5, 179], [20, 5, -179]])
    roll, pitch, yaw = track.attitude_at([0.5])[0]
    assert (roll, pitch) == (15.0, 0.0)
    assert abs(yaw) == pytest.approx(180.0)  # through 180, not through 0
    assert track.attitude_at([0.25])[0][2] == pytest.approx(179.5)
    with pytest.raises(ValueError, match="no attitude"):
        TruthTrack([0.0, 1.0], [[0, 0, 0]] * 2).attitude_at([0.5])


def test_the_motion_capture_cache_pairs_as_a_track_of_its_samples_does() -> None:
    def truth(t: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        return (math.sin(t), math.cos(t), 0.1 * t), (0.0, 0.0, (100.0 * t + 180.0) % 360.0 - 180.0)

    cache = TruthCache(truth)
    k = np.arange(0, 401)
    samples = [truth(float(i) / RATE_HZ) for i in k]
    track = TruthTrack(k / RATE_HZ, [p for p, _ in samples], [a for _, a in samples])
    for t in np.linspace(0.01, 1.99, 37):
        pos, att = cache.at(float(t))
        np.testing.assert_allclose(pos, track.position_at(t)[0], atol=1e-12)
        np.testing.assert_allclose(att, track.attitude_at(t)[0], atol=1e-9)
        assert np.linalg.norm(np.array(pos) - truth(float(t))[0]) < 1e-4  # 200 Hz is dense enough
