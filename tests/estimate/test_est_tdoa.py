"""The host's TDoA model on synthetic flights with truth: the measurement model and its noise
covariance against the data, the bound against Monte Carlo, the fix without a prior, and the
EKF's accuracy against the bound, its covariance against its actual errors, its robustness to
NLOS, lost packets and a dead anchor."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from uwbloc.configfile import ConfigError
from uwbloc.estimate.config import LocalizerConfig
from uwbloc.estimate.tdoa import (
    TdoaBatch,
    TdoaBatchError,
    crlb_covariance,
    noise_covariance,
    predict,
    ring_pairs,
)
from uwbloc.estimate.tdoa_config import TdoaConfig
from uwbloc.estimate.tdoa_localizer import TdoaLocalizer
from uwbloc.estimate.tdoa_solver import solve
from uwbloc.estimate.types import BatchError

from .tdoa_synth import TdoaFlight, TdoaSimConfig, fly, measure, room8


@dataclasses.dataclass
class Score:
    rmse: float
    bound: float
    nees: np.ndarray
    statuses: dict[str, int]
    errors: np.ndarray

    @property
    def coverage95(self) -> float:
        return float(np.mean(self.nees < 7.815))  # chi-square 3 dof, 95 %


def score(flight: TdoaFlight, cfg: TdoaConfig = TdoaConfig(), start: tuple[float, float, float] | None = None,
          from_s: float = 1.0) -> Score:
    loc = TdoaLocalizer(cfg, flight.anchors, start)
    errs, nees, bound, statuses = [], [], [], {}
    for k, b in enumerate(flight.batches):
        est = loc.update(b)
        if est is None:
            continue
        statuses[est.status] = statuses.get(est.status, 0) + 1
        if b.t < from_s:
            continue
        truth = flight.truth_at(b.t)
        e = est.position - truth
        errs.append(e)
        nees.append(float(e @ np.linalg.solve(est.covariance, e)))
        if k % 10 == 0:
            pairs = list(zip(b.anchor_a.tolist(), b.anchor_b.tolist()))
            bound.append(np.trace(crlb_covariance(flight.anchors, truth, pairs, flight.cfg.tdoa_std_m, b.count,
                                                  cfg.arrival_share)))
    errors = np.array(errs)
    return Score(float(np.sqrt(np.mean(np.sum(errors ** 2, axis=1)))), float(np.sqrt(np.mean(bound))),
                 np.array(nees), statuses, errors)


# --- the model


def test_prediction_is_distance_to_b_minus_distance_to_a_and_its_gradient_is_exact() -> None:
    anchors = room8()
    p = np.array([1.3, 4.1, 0.9])
    a, b = anchors.positions[[0, 2, 5]], anchors.positions[[1, 3, 7]]
    h, g = predict(p, a, b)
    assert np.allclose(h, np.linalg.norm(p - b, axis=1) - np.linalg.norm(p - a, axis=1))
    eps = 1e-6
    num = np.stack([(predict(p + eps * e, a, b)[0] - predict(p - eps * e, a, b)[0]) / (2 * eps) for e in np.eye(3)], 1)
    assert np.allclose(g, num, atol=1e-8)


def test_noise_covariance_matches_the_broadcast_chain() -> None:
    """Per-poll pair means of a hovering tag: their sample covariance against the model's."""
    anchors = room8()
    # 16 ms polls of 0.5 ms slots: every pair four times per poll, one model matrix for all
    cfg = TdoaSimConfig(duration_s=60.0, poll_s=0.016, omega=0.0, height_m=1.2, loss=0.0, tdoa_std_m=0.15, seed=4)
    flight = fly(cfg, anchors)
    pairs = ring_pairs(anchors)
    rows = []
    for b in flight.batches[2:]:
        got = dict(zip(zip(b.anchor_a.tolist(), b.anchor_b.tolist()), zip(b.tdoa_m.tolist(), b.count.tolist())))
        if all(p in got and got[p][1] == 4 for p in pairs):
            rows.append([got[p][0] for p in pairs])
    sample = np.cov(np.array(rows).T)
    model = noise_covariance(np.array([a for a, _ in pairs]), np.array([b for _, b in pairs]),
                             np.full(len(pairs), 4), cfg.tdoa_std_m, 1 / 3)
    assert len(rows) > 1000
    assert np.allclose(np.diag(sample), np.diag(model), rtol=0.15)
    off = ~np.eye(len(pairs), dtype=bool)
    assert np.max(np.abs(sample[off] - model[off])) < 0.15 * model[0, 0]
    # neighbouring pairs of the ring really are correlated, with the model's signs
    strong = np.abs(model[off]) > 0.1 * model[0, 0]
    assert np.all(np.sign(sample[off][strong]) == np.sign(model[off][strong]))
    assert np.all(np.linalg.eigvalsh(model) > 0)


def test_the_bound_is_what_a_single_poll_fix_achieves() -> None:
    anchors = room8()
    p = np.array([2.2, 3.7, 1.1])
    pairs = ring_pairs(anchors)
    a = np.array([x for x, _ in pairs])
    b = np.array([y for _, y in pairs])
    count = np.full(len(pairs), 4)
    r = noise_covariance(a, b, count, 0.15, 1 / 3)
    h, _ = predict(p, anchors.positions[a - 1], anchors.positions[b - 1])
    rng = np.random.default_rng(2)
    noise = rng.multivariate_normal(np.zeros(len(pairs)), r, 250)
    fixes = np.array([solve(anchors, a, b, h + e, r).position for e in noise])
    bound = crlb_covariance(anchors, p, pairs, 0.15, count, 1 / 3)
    emp = np.cov((fixes - p).T)
    assert np.trace(emp) / np.trace(bound) == pytest.approx(1.0, abs=0.2)
    assert np.linalg.norm(fixes.mean(axis=0) - p) < 0.01


def test_a_fix_without_a_prior_finds_the_tag_anywhere_in_the_room() -> None:
    anchors = room8()
    rng = np.random.default_rng(8)
    pairs = ring_pairs(anchors)
    a = np.array([x for x, _ in pairs])
    b = np.array([y for _, y in pairs])
    r = np.eye(len(pairs)) * 0.05 ** 2
    for p in rng.uniform((0.2, 0.2, 0.1), (5.8, 5.8, 2.9), (50, 3)):
        h, _ = predict(p, anchors.positions[a - 1], anchors.positions[b - 1])
        res = solve(anchors, a, b, h, r)
        assert res.ok and np.linalg.norm(res.position - p) < 1e-3, (p, res.position)
    # three pairs over four anchors: still a fix, with the start point's help on ambiguity
    p = np.array([3.0, 2.0, 1.0])
    sub = ([1, 2, 3], [2, 3, 4])
    h, _ = predict(p, anchors.positions[np.array(sub[0]) - 1], anchors.positions[np.array(sub[1]) - 1])
    res = solve(anchors, np.array(sub[0]), np.array(sub[1]), h, np.eye(3) * 1e-4, start=np.array([3.1, 2.1, 1.0]))
    assert np.linalg.norm(res.position - p) < 1e-3
    few = solve(anchors, np.array([1, 2]), np.array([2, 3]), h[:2], np.eye(2) * 1e-4)
    assert few.status == "insufficient"


# --- the filter


def test_accuracy_beats_the_per_poll_bound_and_the_covariance_is_honest() -> None:
    s = score(fly(TdoaSimConfig(duration_s=20.0, tdoa_std_m=0.15, loss=0.05, seed=1)))
    print(f"TDoA EKF, 0.15 m per TDoA: rmse {s.rmse * 100:.2f} cm, per-poll bound {s.bound * 100:.2f} cm, "
          f"ratio {s.rmse / s.bound:.2f}, NEES {s.nees.mean():.2f}, 95% coverage {s.coverage95:.3f}")
    assert s.statuses.get("init") == 1 and s.statuses["ok"] > 1300
    assert s.rmse < 0.8 * s.bound  # a motion model over many polls beats one poll's bound
    assert 1.5 < s.nees.mean() < 4.5  # 3 for a consistent filter
    assert s.coverage95 > 0.9


def test_noise_free_tdoa_gives_the_trajectory() -> None:
    s = score(fly(TdoaSimConfig(duration_s=10.0, tdoa_std_m=1e-4, loss=0.0, seed=2)), TdoaConfig(tdoa_std_m=1e-3))
    assert s.rmse < 0.005  # what is left is the motion model's lag on the figure-8's turns


def test_nlos_anchors_are_caught_by_their_delay() -> None:
    flight = fly(TdoaSimConfig(duration_s=12.0, nlos_prob=0.05, seed=6))
    clean = score(fly(TdoaSimConfig(duration_s=12.0, seed=6)))
    robust = score(flight)
    plain = score(flight, TdoaConfig(nlos_sigma=0.0, huber_k=0.0, gate_sigma=1e6))
    print(f"5% NLOS: robust {robust.rmse * 100:.1f} cm, without {plain.rmse * 100:.1f} cm, "
          f"clean {clean.rmse * 100:.1f} cm")
    assert robust.rmse < 0.6 * plain.rmse
    assert robust.rmse < 2.0 * clean.rmse
    assert robust.coverage95 > 0.85


def test_lost_packets_and_a_dead_anchor() -> None:
    s = score(fly(TdoaSimConfig(duration_s=20.0, loss=0.3, dead={3: 8.0}, seed=9)))
    assert s.statuses.get("init") == 1 and s.rmse < 0.08 and s.coverage95 > 0.9
    late = s.errors[-300:]
    assert np.sqrt(np.mean(np.sum(late ** 2, axis=1))) < 0.1


def test_a_given_take_off_point_starts_the_track_there() -> None:
    flight = fly(TdoaSimConfig(duration_s=3.0, seed=10))
    start = tuple(flight.truth_at(0.0))
    loc = TdoaLocalizer(TdoaConfig(), flight.anchors, start)
    first = loc.update(flight.batches[0])
    assert first is not None and first.status == "ok" and np.linalg.norm(first.position - start) < 0.1
    s = score(flight, start=start, from_s=0.0)
    assert "init" not in s.statuses and s.rmse < 0.08
    # a wrong take-off point is overruled by the data: the track restarts from a fix
    wrong = score(flight, start=(5.5, 0.5, 0.2), from_s=1.0)
    assert wrong.statuses.get("init", 0) >= 1 and wrong.rmse < 0.08


def test_bad_batches_are_refused_by_name() -> None:
    loc = TdoaLocalizer(TdoaConfig(), room8())
    one = np.array([1])
    with pytest.raises(TdoaBatchError, match="anchor 9"):
        loc.update(TdoaBatch(0.1, one, np.array([9]), np.array([0.5]), one, np.array([0.1])))
    with pytest.raises(BatchError, match="length"):
        loc.update(TdoaBatch(0.1, one, np.array([2, 3]), np.array([0.5]), one, np.array([0.1])))
    with pytest.raises(BatchError, match="itself"):
        loc.update(TdoaBatch(0.1, one, one, np.array([0.5]), one, np.array([0.1])))
    assert loc.update(TdoaBatch(0.1, one, np.array([2]), np.array([0.5]), one, np.array([0.1]))) is None


def test_tdoa_settings_are_a_host_section() -> None:
    cfg = LocalizerConfig.from_mapping({"tdoa": {"tdoa_std_m": 0.2, "nlos_sigma": 0}})
    assert cfg.tdoa.tdoa_std_m == 0.2 and cfg.tdoa.nlos_sigma == 0
    with pytest.raises(ConfigError, match="host.tdoa.arrival_share"):
        LocalizerConfig.from_mapping({"tdoa": {"arrival_share": 0.9}})
    with pytest.raises(ConfigError, match="host.tdoa.sigma"):
        LocalizerConfig.from_mapping({"tdoa": {"sigma": 1}})


def test_synthetic_measurements_follow_the_ring() -> None:
    m = measure(TdoaSimConfig(duration_s=1.0, loss=0.0), room8())
    assert len(m.t) >= 1990 and set(zip(m.a.tolist(), m.b.tolist())) == {(1, 2), (2, 3), (3, 4), (4, 5), (5, 6),
                                                                          (6, 7), (7, 8), (8, 1)}
