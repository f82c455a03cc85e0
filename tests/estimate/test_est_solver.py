"""Gauss-Newton solver: convergence, forms, robust loss, offset unknown, degenerate geometry."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.config import SolverConfig
from uwbloc.estimate.solver import GaussNewtonSolver, solve_position

from uwbloc.bench.synthetic import room_anchors

ANCHORS = room_anchors()
IDX = list(range(len(ANCHORS)))


def ranges(p: np.ndarray, anchors: AnchorSet = ANCHORS) -> list[float]:
    return np.linalg.norm(np.asarray(p) - anchors.positions, axis=1).tolist()


@settings(max_examples=60, deadline=None)
@given(st.floats(0.2, 5.8), st.floats(0.2, 5.8), st.floats(0.3, 2.7), st.sampled_from(["range", "squared"]))
def test_noiseless_fix_is_exact(x: float, y: float, z: float, form: str) -> None:
    p = np.array([x, y, z])
    solver = GaussNewtonSolver(ANCHORS, SolverConfig(residual=form, loss="linear", tolerance_m=1e-9, max_iterations=30))
    r = solver.solve(IDX, ranges(p))
    assert r.status == "ok"
    np.testing.assert_allclose(r.position, p, atol=1e-6)
    assert np.max(np.abs(r.residuals_m)) < 1e-5


@pytest.mark.parametrize("form", ["range", "squared"])
@pytest.mark.parametrize("init", ["seed", "linear", "centroid"])
def test_converges_from_seed_start_and_from_no_prior(form: str, init: str) -> None:
    rng = np.random.default_rng(4)
    solver = GaussNewtonSolver(ANCHORS, SolverConfig(residual=form, loss="linear", init=init, max_iterations=50))
    for _ in range(50):
        p = rng.uniform([0.5, 0.5, 0.5], [5.5, 5.5, 2.5])
        d = np.array(ranges(p)) + rng.normal(0, 0.05, len(IDX))
        r = solver.solve(IDX, d.tolist())
        assert r.status == "ok", (p, r)
        assert np.linalg.norm(r.position - p) < 0.3


def test_seed_start_needs_more_iterations_than_linear_init() -> None:
    p = np.array([2.0, 3.5, 1.0])
    d = ranges(p)
    seed = GaussNewtonSolver(ANCHORS, SolverConfig(loss="linear", init="seed")).solve(IDX, d)
    lin = GaussNewtonSolver(ANCHORS, SolverConfig(loss="linear", init="linear")).solve(IDX, d)
    assert seed.status == lin.status == "ok"
    assert lin.iterations < seed.iterations


def test_warm_start_converges_in_few_iterations() -> None:
    solver = GaussNewtonSolver(ANCHORS, SolverConfig(loss="linear"))
    p = np.array([3.0, 2.0, 1.0])
    r = solver.solve(IDX, ranges(p), start=p + 0.02)
    assert r.status == "ok" and r.iterations <= 3
    np.testing.assert_allclose(r.position, p, atol=1e-4)


def test_robust_loss_beats_least_squares_under_outliers() -> None:
    rng = np.random.default_rng(7)
    errs: dict[str, list[float]] = {"linear": [], "huber": [], "cauchy": []}
    for _ in range(300):
        p = rng.uniform([1, 1, 0.5], [5, 5, 2])
        d = np.array(ranges(p)) + rng.normal(0, 0.05, 6)
        d[rng.integers(6)] += 0.5  # one NLOS-like outlier per fix
        for loss in errs:
            r = GaussNewtonSolver(ANCHORS, SolverConfig(loss=loss)).solve(IDX, d.tolist())
            errs[loss].append(float(np.linalg.norm(r.position - p)))
    rmse = {k: math.sqrt(np.mean(np.square(v))) for k, v in errs.items()}
    median = {k: float(np.median(v)) for k, v in errs.items()}
    # Huber bounds the outlier's pull; Cauchy (started from Huber) mostly rejects it outright
    assert rmse["huber"] < 0.85 * rmse["linear"], rmse
    assert rmse["cauchy"] < 0.85 * rmse["linear"], rmse
    assert median["huber"] < 0.6 * median["linear"], median
    assert median["cauchy"] < 0.4 * median["linear"], median


def test_offset_unknown_recovers_common_bias() -> None:
    rng = np.random.default_rng(2)
    solver = GaussNewtonSolver(ANCHORS, SolverConfig(loss="linear", estimate_offset=True))
    plain = GaussNewtonSolver(ANCHORS, SolverConfig(loss="linear"))
    offs, err_off, err_plain = [], [], []
    for _ in range(200):
        p = rng.uniform([1, 1, 0.5], [5, 5, 2])
        d = (np.array(ranges(p)) + 0.20 + rng.normal(0, 0.02, 6)).tolist()
        r = solver.solve(IDX, d)
        assert r.status == "ok" and r.covariance is not None and r.covariance.shape == (4, 4)
        offs.append(r.offset_m)
        err_off.append(np.linalg.norm(r.position - p))
        err_plain.append(np.linalg.norm(plain.solve(IDX, d).position - p))
    assert abs(np.mean(offs) - 0.20) < 0.01
    assert np.mean(err_off) < 0.5 * np.mean(err_plain)


def test_weights_follow_sigma() -> None:
    p = np.array([2.5, 3.0, 1.2])
    d = np.array(ranges(p))
    d[0] += 0.3
    plain = GaussNewtonSolver(ANCHORS, SolverConfig(loss="linear"))
    even = plain.solve(IDX, d.tolist(), sigma=[0.05] * 6)
    trusted_less = plain.solve(IDX, d.tolist(), sigma=[5.0] + [0.05] * 5)
    assert np.linalg.norm(trusted_less.position - p) < 0.1 * np.linalg.norm(even.position - p)
    # covariance is in m^2 when sigma is given: a 5 cm ranging gives a cm-level fix
    assert 1e-4 < np.trace(even.covariance) < 0.05


def test_coplanar_and_collinear_anchors_are_degenerate_not_nan() -> None:
    flat = AnchorSet.from_mapping({1: (0, 0, 2.5), 2: (6, 0, 2.5), 3: (6, 6, 2.5), 4: (0, 6, 2.5), 5: (3, 0, 2.5)})
    r = solve_position(flat, ranges([2.0, 3.0, 1.0], flat))
    assert r.status == "degenerate" and np.all(np.isfinite(r.position)) and r.covariance is None
    line = AnchorSet.from_mapping({1: (0, 0, 1), 2: (2, 0, 1), 3: (4, 0, 1), 4: (6, 0, 1), 5: (8, 0, 1)})
    r = solve_position(line, ranges([2.0, 3.0, 1.0], line))
    assert r.status == "degenerate" and np.all(np.isfinite(r.position))
    r2 = solve_position(line, ranges([2.0, 3.0, 1.0], line), solve_z=False, fixed_z=1.0)
    assert r2.status == "degenerate"
    # the same flat anchors are fine for a 2D fix at known height
    r3 = solve_position(flat, ranges([2.0, 3.0, 1.0], flat), solve_z=False, fixed_z=1.0)
    assert r3.status == "ok"
    np.testing.assert_allclose(r3.position, [2.0, 3.0, 1.0], atol=1e-4)


def test_ill_conditioned_geometry_is_degenerate() -> None:
    # anchors nearly on a line seen from the tag: J^T J has a tiny eigenvalue
    a = AnchorSet.from_mapping({1: (0, 0, 1), 2: (1, 0, 1.001), 3: (2, 0.001, 1), 4: (3, 0, 1.0), 5: (4, 0.0, 0.999)})
    r = solve_position(a, ranges([2.0, 10.0, 5.0], a), SolverConfig(max_condition=1e6))
    assert r.status == "degenerate"
    assert r.condition > 1e6 and np.all(np.isfinite(r.position))


def test_insufficient_anchors() -> None:
    solver = GaussNewtonSolver(ANCHORS)
    r = solver.solve([0, 1, 2], ranges([3, 3, 1])[:3])
    assert r.status == "insufficient" and np.all(np.isfinite(r.position))
    r = solver.solve([0, 1, 2, 3], ranges([3, 3, 1])[:4], estimate_offset=True)
    assert r.status == "insufficient"
    two_d = GaussNewtonSolver(ANCHORS, solve_z=False, fixed_z=1.0)
    assert two_d.solve([0, 1], ranges([3, 3, 1])[:2]).status == "insufficient"
    r = two_d.solve([0, 1, 2], ranges([3, 3, 1])[:3])
    assert r.status == "ok"
    np.testing.assert_allclose(r.position, [3, 3, 1], atol=1e-4)


def test_start_on_an_anchor_does_not_crash() -> None:
    p = np.array([2.0, 2.0, 1.0])
    r = GaussNewtonSolver(ANCHORS, SolverConfig(loss="linear")).solve(IDX, ranges(p), start=ANCHORS.positions[0])
    assert r.status == "ok"
    np.testing.assert_allclose(r.position, p, atol=1e-4)


def test_squared_and_range_forms_agree_without_noise_but_range_form_is_better_with_noise() -> None:
    rng = np.random.default_rng(11)
    err = {"range": [], "squared": []}
    for _ in range(300):
        p = rng.uniform([0.5, 0.5, 0.5], [5.5, 5.5, 2.5])
        d = (np.array(ranges(p)) + rng.normal(0, 0.05, 6)).tolist()
        for form in err:
            r = GaussNewtonSolver(ANCHORS, SolverConfig(residual=form, loss="linear")).solve(IDX, d)
            err[form].append(float(np.sum((r.position - p) ** 2)))
    # the range form is the maximum-likelihood estimate; the squared form weights far anchors up
    assert np.mean(err["range"]) < np.mean(err["squared"])
