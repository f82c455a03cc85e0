"""Pair statistics, the refinement, antenna-delay offsets and the whole chain on synthetic
readings with known truth."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from uwbloc.calibrate.delays import fit_delays, unknowns, write_host_config
from uwbloc.calibrate.errors import CalibrationError
from uwbloc.calibrate.frame import to_frame
from uwbloc.calibrate.pairs import PairFilter, Reading, pair_stats
from uwbloc.calibrate.refine import refine
from uwbloc.calibrate.solve import CalibrationOptions, calibrate
from uwbloc.host_settings import load_host_config

ROOM6 = np.array([(0, 0, 0.2), (0, 6, 0.2), (6, 0, 0.2), (6, 6, 0.2), (2, 3, 2.9), (4, 3, 2.9)], float)
ROOM10 = np.vstack([ROOM6, [(0.1, 3, 2.0), (5.9, 3, 1.2), (3, 0.1, 1.6), (3, 5.9, 0.8)]])


def readings(room: np.ndarray, n: int = 20, noise: float = 0.05, offsets: np.ndarray | None = None,
             nlos: float = 0.0, seed: int = 0, skip: tuple[int, ...] = ()) -> list[Reading]:
    """n readings per direction and pair, ids 1..len(room)."""
    rng = np.random.default_rng(seed)
    b = np.zeros(len(room)) if offsets is None else offsets
    out = []
    for i, j in itertools.permutations(range(len(room)), 2):
        if i + 1 in skip or j + 1 in skip:
            continue
        d = float(np.linalg.norm(room[i] - room[j])) + b[i] + b[j]
        for k in range(n):
            extra = 0.5 if rng.random() < nlos else 0.0
            out.append(Reading(i + 1, j + 1, k, d + extra + rng.normal(0, noise)))
    return out


def frame_error(cal, room: np.ndarray) -> float:
    ids = sorted(cal.results)
    r1, r2, r3 = (room[r - 1] for r in cal.references)
    truth = to_frame(room, r1, r2, r3)
    return float(np.sqrt(np.mean([np.sum((cal.results[a].frame_position - truth[a - 1]) ** 2) for a in ids])))


def test_pair_stats_pool_directions_and_reject_nlos() -> None:
    rs = readings(ROOM6[:2], n=30, noise=0.03, nlos=0.1, seed=1)
    (s,) = pair_stats(rs).values()
    assert s.pair == (1, 2) and s.received == 60
    assert 3 <= s.rejected <= 12                                  # the 0.5 m long ones, not more
    assert s.mean_m == pytest.approx(6.0, abs=0.015)
    assert 0.02 < s.std_m < 0.04 and s.sem_m == pytest.approx(s.std_m / np.sqrt(s.used))
    assert s.forward_m is not None and s.backward_m is not None
    raw = np.mean([r.distance_m for r in rs])
    assert raw > s.mean_m + 0.02                                  # without rejection: biased long


def test_pair_stats_drop_thin_pairs_and_bad_readings() -> None:
    rs = [Reading(1, 2, 0, 3.0), Reading(2, 1, 0, 3.01), Reading(1, 3, 0, 0.0), Reading(1, 1, 0, 2.0),
          Reading(1, 3, 1, float("nan"))]
    assert pair_stats(rs, PairFilter(min_used=3)) == {}
    assert set(pair_stats(rs, PairFilter(min_used=2))) == {(1, 2)}


def test_six_anchors_with_5cm_noise_within_5cm_rms() -> None:
    cal = calibrate(readings(ROOM6, seed=2), range(1, 7))
    assert frame_error(cal, ROOM6) < 0.05
    assert cal.references == (1, 2, 3) and not cal.not_located and not cal.mirrored
    # The seed (4.3.4): the full solver barely moves the three-variable solutions — true off the
    # reference plane; anchor 4, in it, has z = sqrt(w) from noisy w, which only the pairs fix.
    assert all(cal.results[a].shift_m < 0.02 for a in (2, 3, 5, 6))
    assert cal.results[4].shift_m > 0.02 and abs(cal.results[4].frame_position[2]) < 0.05
    assert cal.delays.applied == "none"                            # no offsets in the data


def test_refinement_moves_a_poor_first_estimate() -> None:
    ids = range(1, 7)
    frame = to_frame(ROOM6, ROOM6[0], ROOM6[1], ROOM6[2])
    pairs = {(i + 1, j + 1): (float(np.linalg.norm(frame[i] - frame[j])), 0.01)
             for i, j in itertools.combinations(range(6), 2)}
    start = {a: frame[a - 1] + (np.array([0.3, -0.2, 0.4]) if a > 3 else 0) for a in ids}
    ref = refine(start, pairs, (1, 2, 3))
    assert ref.converged and ref.chi2 < 1e-12
    for a in ids:
        np.testing.assert_allclose(ref.positions[a], frame[a - 1], atol=1e-6)
    assert ref.positions[1].tolist() == [0, 0, 0] and ref.positions[3][1:].tolist() == [0, 0]


def test_per_anchor_offsets_recovered_with_ten_anchors() -> None:
    rng = np.random.default_rng(4)
    b = rng.normal(0, 0.12, len(ROOM10))
    cal = calibrate(readings(ROOM10, offsets=b, seed=4), range(1, 11))
    assert cal.delays.applied == "per-anchor"
    est = np.array([cal.results[a].offset_m for a in range(1, 11)])
    assert np.sqrt(np.mean((est - b) ** 2)) < 0.03                    # truth std 12 cm
    assert frame_error(cal, ROOM10) < 0.06
    plain = calibrate(readings(ROOM10, offsets=b, seed=4), range(1, 11), CalibrationOptions(delays="off"))
    assert frame_error(plain, ROOM10) > 2 * frame_error(cal, ROOM10)  # ignoring them costs accuracy


def test_offsets_that_are_not_there_are_not_applied() -> None:
    cal = calibrate(readings(ROOM10, seed=5), range(1, 11))
    assert cal.delays.applied == "none" and cal.delays.estimate is not None
    assert "not significant" in cal.delays.note and cal.offsets_applied == {}


def test_six_anchors_cannot_give_per_anchor_offsets() -> None:
    assert unknowns(6, "per-anchor") == 18 > 15
    frame = to_frame(ROOM6, ROOM6[0], ROOM6[1], ROOM6[2])
    init = {a: frame[a - 1] for a in range(1, 7)}
    pairs = {(i + 1, j + 1): (float(np.linalg.norm(frame[i] - frame[j])) + 0.2, 0.01)
             for i, j in itertools.combinations(range(6), 2)}
    with pytest.raises(CalibrationError, match="6 anchors give 15 pairs for 18 unknowns"):
        fit_delays(init, pairs, (1, 2, 3), "per-anchor")
    fit = fit_delays(init, pairs, (1, 2, 3), "auto")                    # a common 10 cm each: found
    assert fit.applied == "common"
    assert fit.refinement.offsets_m[4] == pytest.approx(0.1, abs=1e-6)


def test_an_anchor_without_data_is_named_and_the_rest_solved() -> None:
    cal = calibrate(readings(ROOM6, seed=6, skip=(4,)), range(1, 7))
    assert set(cal.results) == {1, 2, 3, 5, 6} and "no distance measured" in cal.not_located[4]
    assert frame_error(cal, ROOM6) < 0.05


def test_a_missing_reference_anchor_moves_the_frame_and_says_so() -> None:
    cal = calibrate(readings(ROOM6, seed=7, skip=(1,)), range(1, 7))
    assert cal.references == (2, 3, 4)
    assert any("built on anchors 2, 3, 4" in w for w in cal.warnings)
    with pytest.raises(CalibrationError, match="reference anchor 1: no distance measured"):
        calibrate(readings(ROOM6, seed=7, skip=(1,)), range(1, 7), CalibrationOptions(references=(1, 2, 3)))


def test_mirror_above_and_offset_options() -> None:
    rs = readings(ROOM6, seed=8)
    base = calibrate(rs, range(1, 7))
    flipped = calibrate(rs, range(1, 7), CalibrationOptions(mirror=True))
    assert flipped.mirrored and not base.mirrored
    np.testing.assert_allclose(flipped.anchors.positions[:, 2], -base.anchors.positions[:, 2])
    below = calibrate(rs, range(1, 7), CalibrationOptions(above=(5, 6)))
    assert not below.mirrored and below.results[5].position[2] > 2
    moved = calibrate(rs, range(1, 7), CalibrationOptions(offset=(1.0, 2.0, 0.2)))
    np.testing.assert_allclose(moved.anchors.positions - base.anchors.positions, np.tile([1, 2, 0.2], (6, 1)))
    np.testing.assert_allclose(moved.results[5].frame_position, base.results[5].frame_position)
    np.testing.assert_allclose(moved.anchors.position(1), [1.0, 2.0, 0.2])   # the room's floor at z = 0


def test_a_bad_pair_is_named() -> None:
    rs = [r if r.pair != (2, 5) else Reading(r.initiator, r.responder, r.index, r.distance_m + 0.3)
          for r in readings(ROOM6, seed=9)]
    cal = calibrate(rs, range(1, 7))
    assert any(w.startswith("pair 2-5:") for w in cal.warnings)


def test_host_config_carries_the_offsets(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "host.yaml"
    write_host_config(path, {1: 0.031, 2: -0.0123}, "per-anchor antenna-delay offsets applied")
    cfg = load_host_config(str(path))
    assert cfg.localizer.anchor_offsets_m == {1: 0.031, 2: -0.0123}


def test_host_config_carries_the_anchors_position_std(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "host.yaml"
    write_host_config(path, {}, "no offsets", {1: (0.0, 0.0, 0.0), 2: (0.12, 0.05, 0.3)})
    cfg = load_host_config(str(path))
    assert cfg.localizer.anchor_position_std_m == {1: (0.0, 0.0, 0.0), 2: (0.12, 0.05, 0.3)}
