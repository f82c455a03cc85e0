"""The first estimate of every anchor (seed 4.3.1, 4.3.4).

Reference anchors r1, r2, r3 (normally 1, 2, 3) define the frame: r1 at the origin, r3 on +x at
d13, r2 in the xy-plane with y > 0, in closed form from d12, d13, d23.

Every other anchor comes from its three distances to the references with the seed's simpler
three-variable solver, started from zero. The seed's trouble at that start is real in x, y, z:
with range residuals |p - a| - d the rows for r1 = 0 divide by zero, and with squared residuals
|p - a|^2 - d^2 the z column of the Jacobian is 2z = 0 — J^T J is singular, and z = 0 is a
stationary point the iteration never leaves, because every reference lies in the plane z = 0.
So the solver works in (x, y, w) with w = z^2: the residuals x^2 + y^2 + w - 2 a.(x, y) + |a|^2 - d^2
have the Jacobian rows [2(x - ax), 2(y - ay), 1], which at zero are [-2 ax, -2 ay, 1]: full rank
whenever the references are not collinear, so Gauss-Newton starts anywhere, zero included. Then
z = +sqrt(w) (w < 0 from noise: the anchor is in the plane, z = 0); the sign of z is the mirror
ambiguity, settled by `choose_signs` between anchors and by the frame's convention overall.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uwbloc.estimate.gauss_newton import CONVERGED, Linearization, gauss_newton

from .errors import CalibrationError

# The reference triangle must not be flat: anchor r2 at least this far from the line r1-r3.
MIN_REFERENCE_HEIGHT_M = 0.3


def reference_frame(refs: tuple[int, int, int], d12: float, d13: float, d23: float) -> np.ndarray:
    """Rows: positions of r1, r2, r3 in the reference frame (seed 4.3.1)."""
    r1, r2, r3 = refs
    if d13 <= 0 or d12 <= 0 or d23 <= 0:
        raise CalibrationError(f"reference anchors {r1}, {r2}, {r3}: a distance is not positive")
    x2 = (d12 * d12 + d13 * d13 - d23 * d23) / (2 * d13)
    y2sq = d12 * d12 - x2 * x2
    if y2sq < MIN_REFERENCE_HEIGHT_M ** 2:
        off = math.sqrt(max(y2sq, 0.0))
        raise CalibrationError(
            f"reference anchors {r1}, {r2}, {r3} are nearly collinear: anchor {r2} is {off:.2f} m off the line "
            f"{r1}-{r3} (need {MIN_REFERENCE_HEIGHT_M} m); place them as a triangle or choose others (--reference)")
    return np.array([[0.0, 0.0, 0.0], [x2, math.sqrt(y2sq), 0.0], [d13, 0.0, 0.0]])


@dataclass(frozen=True)
class Trilateration:
    position: np.ndarray   # (x, y, +sqrt(max(w, 0)))
    w: float               # the solved z^2; negative: noise put the anchor below "in the plane"
    iterations: int
    converged: bool


def trilaterate(refs: np.ndarray, d: np.ndarray, start: tuple[float, float, float] = (0.0, 0.0, 0.0),
                max_iterations: int = 50, tol: float = 1e-10) -> Trilateration:
    """Gauss-Newton in (x, y, w = z^2) on the references' distances; refs (k, 3) with z = 0, k >= 3.
    `start` is (x, y, w); the default is the seed's zero initial condition."""
    a = [(float(x), float(y)) for x, y in np.asarray(refs, dtype=float)[:, :2]]
    c = [ax * ax + ay * ay - float(di) ** 2 for (ax, ay), di in zip(a, d)]  # |a|^2 - d^2

    def linearize(u: list[float]) -> Linearization:
        x, y, w = u
        a00 = a10 = a11 = a20 = a21 = g0 = g1 = g2 = cost = 0.0
        for (ax, ay), ci in zip(a, c):
            e = x * x + y * y + w - 2.0 * (ax * x + ay * y) + ci  # model - measured
            jx, jy = 2.0 * (x - ax), 2.0 * (y - ay)               # and the row [jx, jy, 1]
            a00 += jx * jx
            a10 += jy * jx
            a11 += jy * jy
            a20 += jx
            a21 += jy
            g0 -= jx * e
            g1 -= jy * e
            g2 -= e
            cost += e * e
        return (a00, a10, a11, a20, a21, float(len(a))), (g0, g1, g2), cost, None

    # Three references: a square system, solved by Newton's steps even where the cost rises.
    run = gauss_newton(linearize, list(start), tolerance=tol, max_iterations=max_iterations,
                       monotone=len(a) > 3)
    x, y, w = run.x
    return Trilateration(np.array([x, y, math.sqrt(w) if w > 0 else 0.0]), w, run.iterations, run.status == CONVERGED)


def choose_signs(positions: dict[int, np.ndarray], distances: dict[tuple[int, int], float],
                 fixed: tuple[int, ...]) -> dict[int, np.ndarray]:
    """Each non-reference anchor came out with z >= 0. Their relative signs are measured — by
    the distances between them — only the overall one is not. The anchor farthest from the
    plane keeps z > 0; each next one (by |z|) takes the sign that fits its distances to the
    anchors already signed better."""
    out = {k: v.copy() for k, v in positions.items()}
    order = sorted((k for k in out if k not in fixed), key=lambda k: -abs(out[k][2]))
    signed: list[int] = list(fixed)
    def misfit(k: int, p: np.ndarray) -> float:
        err = 0.0
        for j in signed:
            dj = distances.get((min(j, k), max(j, k)))
            if dj is not None:
                err += (float(np.linalg.norm(p - out[j])) - dj) ** 2
        return err

    for k in order:
        if signed != list(fixed) and out[k][2] != 0.0:
            flipped = out[k] * np.array([1.0, 1.0, -1.0])
            if misfit(k, flipped) < misfit(k, out[k]):
                out[k] = flipped
        signed.append(k)
    return out
