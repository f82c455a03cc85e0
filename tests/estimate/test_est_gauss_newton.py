"""The one Gauss-Newton loop (solver fixes, trilateration, refinement): damping where a step
would raise the cost, singular and diverging problems, packed and dense solves agreeing."""
from __future__ import annotations

import math

import numpy as np
import pytest

from uwbloc.estimate.gauss_newton import (CONVERGED, DIVERGED, SINGULAR, Linearization, condition_1norm,
                                          gauss_newton, packed_size, solve_dense, solve_packed, spd_inverse)


def ranges_model(anchors: np.ndarray, d: np.ndarray) -> tuple[list[float], object]:
    costs: list[float] = []

    def linearize(x: list[float]) -> Linearization:
        diff = np.asarray(x) - anchors
        rng = np.linalg.norm(diff, axis=1)
        jac = diff / rng[:, None]
        r = d - rng
        a = jac.T @ jac
        cost = float(r @ r)
        costs.append(cost)
        return tuple(a[i, j] for i in range(3) for j in range(i + 1)), (jac.T @ r).tolist(), cost, r

    return costs, linearize


def test_a_step_that_raises_the_cost_is_damped_and_the_cost_never_rises() -> None:
    # Started on top of an anchor, where the range's curvature is large: a full Gauss-Newton
    # step from there overshoots (it raises the cost), the damped one does not.
    anchors = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 3.0], [4.0, 4.0, 3.0]])
    truth = np.array([0.63, 3.98, 2.89])
    d = np.linalg.norm(truth - anchors, axis=1) + np.array([0.437, -0.331, 0.224, -0.24, -0.233])
    costs, linearize = ranges_model(anchors, d)
    run = gauss_newton(linearize, [-0.08, 0.047, 0.014], tolerance=1e-9, max_iterations=100)
    assert run.status == CONVERGED
    accepted = [costs[0]]
    for c in costs[1:]:
        if c <= accepted[-1] * (1 + 1e-12):
            accepted.append(c)
    assert len(accepted) < len(costs)  # some steps were refused ...
    assert run.cost == accepted[-1] == min(costs)  # ... and the cost only went down


def test_newton_on_a_square_system_and_the_contraction_exit() -> None:
    # x^2 = 2, y^3 = 3, z = 1: as many equations as unknowns, zero residual at the solution.
    def linearize(x: list[float]) -> Linearization:
        e = np.array([x[0] ** 2 - 2, x[1] ** 3 - 3, x[2] - 1])
        jac = np.diag([2 * x[0], 3 * x[1] ** 2, 1.0])
        a = jac.T @ jac
        return tuple(a[i, j] for i in range(3) for j in range(i + 1)), (-(jac.T @ e)).tolist(), float(e @ e), None

    run = gauss_newton(linearize, [1.0, 1.0, 0.0], tolerance=1e-12, max_iterations=50, monotone=False)
    assert run.status == CONVERGED and run.iterations < 12
    np.testing.assert_allclose(run.x, [math.sqrt(2), 3 ** (1 / 3), 1.0], atol=1e-12)


def test_singular_and_diverging_problems_end_with_a_status() -> None:
    def flat(x: list[float]) -> Linearization:  # nothing depends on x: even damping cannot help
        return (0.0,) * 6, (0.1, 0.1, 0.0), 1.0, None

    assert gauss_newton(flat, [0.0, 0.0, 0.0], tolerance=1e-9, max_iterations=10).status == SINGULAR

    def away(x: list[float]) -> Linearization:  # every step doubles x
        return (1.0, 0.0, 1.0, 0.0, 0.0, 1.0), tuple(x), 0.0, None

    run = gauss_newton(away, [1.0, 1.0, 1.0], tolerance=1e-9, max_iterations=100, bound=1e4)
    assert run.status == DIVERGED


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_packed_and_dense_solves_agree(n: int) -> None:
    rng = np.random.default_rng(n)
    j = rng.normal(size=(n + 3, n))
    a = j.T @ j
    g = rng.normal(size=n)
    packed = tuple(a[i, k] for i in range(n) for k in range(i + 1))
    assert len(packed) == packed_size(n)
    for lam in (0.0, 0.5):
        step, inv = solve_packed(packed, g.tolist(), lam)  # type: ignore[misc]
        dense, _ = solve_dense(a, g.tolist(), lam)  # type: ignore[misc]
        np.testing.assert_allclose(step, dense, rtol=1e-9, atol=1e-12)
    inv = spd_inverse(packed, n)
    assert inv is not None
    full = np.array([[inv[packed_size(max(i, k)) + min(i, k)] for k in range(n)] for i in range(n)])
    np.testing.assert_allclose(full, np.linalg.inv(a), rtol=1e-9, atol=1e-12)
    assert condition_1norm(packed, inv, n) == pytest.approx(np.linalg.cond(a, 1))
