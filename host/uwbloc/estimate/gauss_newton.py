"""The package's one Gauss-Newton loop: the solver's fixes (seed eq. 2.4), the calibration's
trilateration (seed 4.3.4) and its refinement (seed 4.3.3) all iterate here.

A problem is a `linearize(x)` callable returning, at the unknowns x (a list of floats),

    (A, g, cost, extra)    A = G^T W G, g = G^T W r, cost = the (robust) sum of squares

with G the Jacobian of the model and r = measured - model, so that the Gauss-Newton step s
solves A s = g; `extra` is anything the caller wants back from the last accepted point
(residuals, weights). The loop owns the rest:

- a step that raises the cost is not taken: the system is damped, Levenberg-Marquardt style
  (A + lam (diag A + tr(A)/n I)), and solved again from the same point; damping is dropped
  again step by step as steps succeed. Plain Gauss-Newton (lam = 0) is the common case.
  `monotone=False` takes every step: Newton's method on a square system (as many equations as
  unknowns) converges even where the sum of squares rises on the way.
- a singular A is damped once (e.g. an iterate on the anchors' plane); still singular ends the
  loop as "singular".
- converged when the step (of the first `measure` unknowns) is below `tolerance`, or when the
  contraction of the last two steps says the remaining distance is (Gauss-Newton converges
  linearly, at a rate ~ residual / range, so this saves the last, confirming iteration).
- a non-finite iterate, or one whose unknowns sum in magnitude beyond `bound`, ends the loop as
  "diverged".

A is held in whatever form `solve(A, g, lam)` takes: by default `solve_packed`, the lower
triangle packed row by row in a tuple (A[0][0], A[1][0], A[1][1], A[2][0], ...), solved on
plain floats (a closed form up to 3 unknowns, Cholesky above): for 2-4 unknowns that is several
times faster than numpy, whose per-call overhead dominates arrays this small. Large problems
(the calibration's refinement) pass numpy arrays and `solve_dense`.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from operator import add, mul
from typing import Any, NamedTuple

import numpy as np

CONVERGED = "converged"
MAXITER = "maxiter"
STALLED = "stalled"        # no step lowered the cost even strongly damped: the last point stands
SINGULAR = "singular"
DIVERGED = "diverged"

Linearization = tuple[Any, Sequence[float], float, Any]
Linearize = Callable[[list[float]], Linearization]
#: solve(A, g, lam) -> (step, inverse of A or None) or None when singular
Solve = Callable[[Any, Sequence[float], float], "tuple[list[float], Any] | None"]

_MAX_DAMPING = 64.0  # a step shrunk ~65 times that still raises the cost: give up (stalled)


class GaussNewtonRun(NamedTuple):
    x: list[float]          # the solution (or the last iterate, see status)
    status: str             # converged | maxiter | stalled | singular | diverged
    iterations: int         # evaluations of linearize
    normal: Any             # A at the last accepted point
    inverse: Any            # A^-1 there, when the solve computed it undamped (else None)
    cost: float             # at the last accepted point
    extra: Any              # linearize's extra at the last accepted point


def gauss_newton(linearize: Linearize, x0: Sequence[float], *, tolerance: float, max_iterations: int,
                 measure: int | None = None, bound: float = math.inf, solve: Solve | None = None,
                 monotone: bool = True) -> GaussNewtonRun:
    solve_ = solve_packed if solve is None else solve
    n = len(x0)
    inline3 = solve is None and n == 3  # the solver's hot path: solve_packed, written out below
    k = n if measure is None else measure
    tol2 = tolerance * tolerance
    inf = math.inf
    x = x0 if type(x0) is list else list(x0)  # taken over, not copied: steps make new lists
    a, g, cost, extra = linearize(x)
    it = 1
    lam = 0.0
    prev2 = inf
    while True:
        if inline3:
            inv = _inverse3(a if lam == 0.0 else _damped(a, 3, lam))
            singular = inv is None
            if inv is not None:
                i00, i10, i11, i20, i21, i22 = inv
                g0, g1, g2 = g
                s0 = i00 * g0 + i10 * g1 + i20 * g2
                s1 = i10 * g0 + i11 * g1 + i21 * g2
                s2 = i20 * g0 + i21 * g1 + i22 * g2
                c0, c1, c2 = cand = [x[0] + s0, x[1] + s1, x[2] + s2]
                size = abs(c0) + abs(c1) + abs(c2)
                step2 = s0 * s0 + s1 * s1 + (s2 * s2 if k == 3 else 0.0)
        else:
            solved = solve_(a, g, lam)
            singular = solved is None
            if solved is not None:
                step, inv = solved
                cand = list(map(add, x, step))
                size = sum(map(abs, cand))
                step2 = sum(map(mul, step[:k], step[:k]))
        if singular:
            if lam != 0.0:
                return GaussNewtonRun(x, SINGULAR, it, a, None, cost, extra)
            lam = 1e-6  # singular at this iterate: damp once; the verdict comes from the solution
            continue
        if not size < bound:  # also catches NaN
            return GaussNewtonRun(cand, DIVERGED, it, a, None, cost, extra)
        if step2 < tol2:
            return GaussNewtonRun(cand, CONVERGED, it, a, inv if lam == 0.0 else None, cost, extra)
        if step2 < 0.25 * prev2 < inf:
            # contraction rate q = |s|/|s_prev|; what is left is about |s| q / (1 - q)
            q = math.sqrt(step2 / prev2)
            if step2 * q * q < tol2 * (1.0 - q) * (1.0 - q):
                return GaussNewtonRun(cand, CONVERGED, it, a, inv if lam == 0.0 else None, cost, extra)
        if it >= max_iterations:
            return GaussNewtonRun(cand, MAXITER, it, a, inv if lam == 0.0 else None, cost, extra)
        a_new, g_new, cost_new, extra_new = linearize(cand)
        it += 1
        if monotone and not cost_new <= cost * (1.0 + 1e-12):  # worse (or NaN): damp, retry from x
            lam = 1.0 if lam == 0.0 else lam * 4.0
            prev2 = inf
            if lam > _MAX_DAMPING:
                return GaussNewtonRun(x, STALLED, it, a, None, cost, extra)
            continue
        x, a, g, cost, extra = cand, a_new, g_new, cost_new, extra_new
        if lam == 0.0:
            prev2 = step2
        else:
            lam = 0.0 if lam <= 1.0 else lam / 4.0
            prev2 = inf


# --- small systems on plain floats ---------------------------------------------------------


def packed_size(n: int) -> int:
    return n * (n + 1) // 2


def _damped(a: Sequence[float], n: int, lam: float) -> list[float]:
    diag = [a[packed_size(i + 1) - 1] for i in range(n)]
    extra = sum(diag) / n
    out = list(a)
    for i in range(n):
        out[packed_size(i + 1) - 1] = diag[i] + lam * (diag[i] + extra)
    return out


def spd_inverse(a: Sequence[float], n: int) -> tuple[float, ...] | None:
    """Inverse (packed lower triangle) of a symmetric positive semi-definite matrix given
    packed; None when it is singular."""
    if n == 3:
        return _inverse3(a)
    if n == 2:
        a00, a10, a11 = a
        det = a00 * a11 - a10 * a10
        if not det > 0.0:
            return None
        return (a11 / det, -a10 / det, a00 / det)
    if n == 1:
        return (1.0 / a[0],) if a[0] > 0.0 else None
    return _cholesky_inverse(a, n)


def _inverse3(a: Sequence[float]) -> tuple[float, ...] | None:
    """By cofactors: far cheaper than a general solve. A is positive semi-definite by
    construction (G^T W G, W >= 0), so a positive determinant means positive definite."""
    a00, a10, a11, a20, a21, a22 = a
    c00 = a11 * a22 - a21 * a21
    c10 = a21 * a20 - a10 * a22
    c20 = a10 * a21 - a11 * a20
    det = a00 * c00 + a10 * c10 + a20 * c20
    if not det > 0.0:
        return None
    inv_det = 1.0 / det
    return (c00 * inv_det, c10 * inv_det, (a00 * a22 - a20 * a20) * inv_det, c20 * inv_det,
            (a20 * a10 - a00 * a21) * inv_det, (a00 * a11 - a10 * a10) * inv_det)


def _cholesky_inverse(a: Sequence[float], n: int) -> tuple[float, ...] | None:
    low = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = a[packed_size(i) + j]
            li, lj = low[i], low[j]
            for m in range(j):
                s -= li[m] * lj[m]
            if i == j:
                if s <= 1e-300:
                    return None
                li[i] = math.sqrt(s)
            else:
                li[j] = s / lj[j]
    cols = []
    for c in range(n):  # solve L L^T x = e_c
        y = [0.0] * n
        for i in range(n):
            s = 1.0 if i == c else 0.0
            for m in range(i):
                s -= low[i][m] * y[m]
            y[i] = s / low[i][i]
        x = [0.0] * n
        for i in range(n - 1, -1, -1):
            s = y[i]
            for m in range(i + 1, n):
                s -= low[m][i] * x[m]
            x[i] = s / low[i][i]
        cols.append(x)
    return tuple(cols[j][i] for i in range(n) for j in range(i + 1))


def packed_matvec(inv: Sequence[float], g: Sequence[float], n: int) -> list[float]:
    out = [0.0] * n
    for i in range(n):
        row = packed_size(i)
        s = 0.0
        for j in range(n):
            s += (inv[row + j] if j <= i else inv[packed_size(j) + i]) * g[j]
        out[i] = s
    return out


def solve_packed(a: Sequence[float], g: Sequence[float], lam: float) -> tuple[list[float], tuple[float, ...]] | None:
    n = len(g)
    inv = spd_inverse(a if lam == 0.0 else _damped(a, n, lam), n)
    if inv is None:
        return None
    return packed_matvec(inv, g, n), inv


def condition_1norm(a: Sequence[float], inv: Sequence[float], n: int) -> float:
    """||A||_1 ||A^-1||_1 of a symmetric matrix and its inverse, both packed."""
    return _norm1(a, n) * _norm1(inv, n)


def _norm1(m: Sequence[float], n: int) -> float:
    if n == 3:  # the solver's common case, written out
        m00, m10, m11, m20, m21, m22 = map(abs, m)
        return max(m00 + m10 + m20, m10 + m11 + m21, m20 + m21 + m22)
    return max(sum(abs(m[packed_size(max(i, j)) + min(i, j)]) for i in range(n)) for j in range(n))


# --- large systems in numpy -----------------------------------------------------------------


def solve_dense(a: np.ndarray, g: Sequence[float], lam: float) -> tuple[list[float], None] | None:
    """The step for A as a dense numpy matrix (no inverse: too costly to form every step)."""
    n = len(a)
    if lam:
        a = a + lam * (np.diag(np.diag(a)) + np.trace(a) / n * np.eye(n))
    try:
        low = np.linalg.cholesky(a)
    except np.linalg.LinAlgError:
        return None
    y = np.linalg.solve(low, np.asarray(g, dtype=float))
    step = np.linalg.solve(low.T, y)
    return step.tolist(), None
