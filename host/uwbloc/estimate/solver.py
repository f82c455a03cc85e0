"""Gauss-Newton multilateration (seed eq. 2.2-2.8) with weights, robust loss and offsets.

Two residual forms:
  squared  r_i = (d_i - b)^2 - |p - a_i|^2   (seed eq. 2.2, 2.6-2.8)
  range    r_i = d_i - (|p - a_i| + b)       (maximum likelihood for Gaussian ranging noise)
The squared form amplifies errors of long ranges (r ~ 2 d eps) and squares the condition
number, so `range` is the default; `squared` is kept for the seed pipeline.

Note on signs: with the seed's J_r = dr/dbeta (eq. 2.8 is that Jacobian), the Gauss-Newton step
is beta - (J_r^T J_r)^-1 J_r^T r; eq. 2.4's "+" holds for the Jacobian of f instead. Here G is
the Jacobian of the model (range: unit vectors a_i -> p, and 1 for the offset), so the step is
(G^T W G)^-1 G^T W r.

The iteration is the package's one Gauss-Newton loop (gauss_newton.py); this module gives it
the model: residuals and normal equations accumulated on plain Python floats, which for at most
16 anchors and 2-4 unknowns is several times faster than numpy, whose per-call overhead
dominates arrays this small (see bench/solver_bench.py). Degenerate geometry is a status,
never an exception or a NaN.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from collections.abc import Sequence

import numpy as np

from ..anchors import AnchorSet, flat_dimension
from .config import SolverConfig
from .gauss_newton import (CONVERGED, DIVERGED, SINGULAR, Linearization, Linearize, condition_1norm, gauss_newton,
                           packed_size, spd_inverse)

OK = "ok"
DEGENERATE = "degenerate"
INSUFFICIENT = "insufficient"
MAXITER = "maxiter"

_FAR_M = 1.0e4  # an iterate this far from the anchors has diverged


@dataclass
class SolverResult:
    position: np.ndarray  # (3,) metres (z = fixed_z when z is not solved)
    offset_m: float  # common range offset (0 when not estimated)
    covariance: np.ndarray | None  # (n, n) of the unknowns [x, y, (z), (offset)], m^2; None if singular
    residuals_m: np.ndarray  # (M,) d_i - predicted range, in the order of the inputs
    weights: np.ndarray  # (M,) final robust weights (1 = full weight)
    iterations: int
    status: str  # ok | degenerate | insufficient | maxiter
    condition: float  # 1-norm condition number of the normal matrix (inf when singular)

    @property
    def ok(self) -> bool:
        return self.status == OK


def _linearize(rows: Sequence[tuple[float, float, float]], d: Sequence[float], w0: Sequence[float], k: float,
               loss: str, squared: bool, solve_z: bool, fixed_z: float, off: bool) -> Linearize:
    """The model for gauss_newton: unknowns [x, y, (z), (offset)], normal equations of the
    (robustly reweighted) residuals; extra = (residuals, robust weights) in the inputs' order."""
    m = len(rows)
    robust = loss != "linear"
    cauchy = loss == "cauchy"
    sqrt = math.sqrt
    log1p = math.log1p
    ones = [1.0] * m

    def linearize(x: list[float]) -> Linearization:
        px = x[0]
        py = x[1]
        pz = x[2] if solve_z else fixed_z
        b = x[-1] if off else 0.0
        a00 = a10 = a11 = a20 = a21 = a22 = a30 = a31 = a32 = a33 = 0.0
        g0 = g1 = g2 = g3 = cost = 0.0
        res = [0.0] * m
        rw = [1.0] * m if robust else ones  # read only unless the loss is robust
        j = 0
        for (ax, ay, az), dj, wj in zip(rows, d, w0):
            dx = px - ax
            dy = py - ay
            dz = pz - az
            rng = sqrt(dx * dx + dy * dy + dz * dz)
            if rng < 1e-9:
                rng = 1e-9  # on top of an anchor: direction undefined, keep it finite
            if squared:
                db = dj - b
                r = db * db - rng * rng
                gx = 2.0 * dx
                gy = 2.0 * dy
                gz = 2.0 * dz
                gb = 2.0 * db
                scale = 2.0 * (db if db > 0.1 else 0.1) * k  # r ~ 2 d eps: the loss scale in m^2
            else:
                r = dj - rng - b
                inv_r = 1.0 / rng
                gx = dx * inv_r
                gy = dy * inv_r
                gz = dz * inv_r
            res[j] = r
            if robust:
                if not squared:
                    scale = k
                u = (r if r > 0.0 else -r) / scale
                if cauchy:
                    u2 = u * u
                    rwj = 1.0 / (1.0 + u2)
                    cost += wj * scale * scale * log1p(u2)
                elif u <= 1.0:
                    rwj = 1.0
                    cost += wj * r * r
                else:
                    rwj = 1.0 / u
                    cost += wj * scale * scale * (2.0 * u - 1.0)
                rw[j] = rwj
                wj *= rwj
            else:
                cost += wj * r * r
            j += 1
            wx = wj * gx
            wy = wj * gy
            wz = wj * gz
            a00 += wx * gx
            a10 += wy * gx
            a11 += wy * gy
            a20 += wz * gx
            a21 += wz * gy
            a22 += wz * gz
            g0 += wx * r
            g1 += wy * r
            g2 += wz * r
            if off:
                if not squared:
                    gb = 1.0  # d(range + b)/db
                wb = wj * gb
                a30 += wb * gx
                a31 += wb * gy
                a32 += wb * gz
                a33 += wb * gb
                g3 += wb * r
        extra = (res, rw)
        if solve_z:
            if off:
                return (a00, a10, a11, a20, a21, a22, a30, a31, a32, a33), (g0, g1, g2, g3), cost, extra
            return (a00, a10, a11, a20, a21, a22), (g0, g1, g2), cost, extra
        if off:
            return (a00, a10, a11, a30, a31, a33), (g0, g1, g3), cost, extra
        return (a00, a10, a11), (g0, g1), cost, extra

    return linearize


def _unpacked(inv: Sequence[float], n: int) -> np.ndarray:
    if n == 3:
        i00, i10, i11, i20, i21, i22 = inv
        return np.array(((i00, i10, i20), (i10, i11, i21), (i20, i21, i22)))
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            out[i, j] = out[j, i] = inv[packed_size(i) + j]
    return out


class _Subset:
    """Constants of one subset of anchors (see GaussNewtonSolver._subset)."""

    __slots__ = ("flat", "rows", "lin")

    def __init__(self, solver: GaussNewtonSolver, key: tuple[int, ...]) -> None:
        pos = solver.anchors.positions[list(key)]
        self.rows = [solver.as_row(i) for i in key]
        flat_pos = pos if solver.solve_z else np.c_[pos[:, :2], np.zeros(len(key))]
        rank, _ = flat_dimension(flat_pos)
        self.flat = rank < (3 if solver.solve_z else 2)
        self.lin = None
        if self.flat or len(key) < (4 if solver.solve_z else 3):
            return
        if solver.solve_z:
            kk = [float(p @ p) for p in pos]
            mean = pos.mean(axis=0)
            c = pos - mean
            scatter = c.T @ c
        else:
            kk = [float(p[0] ** 2 + p[1] ** 2) for p in pos]
            mean = np.r_[pos[:, :2].mean(axis=0), 0.0]
            c = pos[:, :2] - mean[:2]
            scatter = c.T @ c
        if np.linalg.cond(scatter) > 1e8:
            return
        inv = np.linalg.inv(scatter)
        tri = (inv[0, 0], inv[1, 0], inv[1, 1], inv[2, 0], inv[2, 1], inv[2, 2]) if solver.solve_z else (
            inv[0, 0], inv[1, 0], inv[1, 1])
        centred = [tuple(float(v) for v in row) for row in pos - mean]  # a_i - a_mean
        self.lin = (centred, tuple(float(v) for v in tri), kk)


class GaussNewtonSolver:
    """One solver per anchor set and configuration; `solve` is the per-fix call.

    solve_z=False fixes z at `fixed_z` and solves x, y (2D). Readings are passed as anchor
    indices into the AnchorSet plus distances, so the geometry check can be cached per subset.
    """

    def __init__(self, anchors: AnchorSet, config: SolverConfig | None = None, *, solve_z: bool = True,
                 fixed_z: float = 1.0) -> None:
        self.anchors = anchors
        cfg = config or SolverConfig()
        # "auto" means the method's choice (LocalizerConfig.resolved_solver); standalone it is
        # the non-seed one.
        self.config = dataclasses.replace(
            cfg,
            residual="range" if cfg.residual == "auto" else cfg.residual,
            loss="huber" if cfg.loss == "auto" else cfg.loss,
            init="linear" if cfg.init == "auto" else cfg.init,
        )
        self.solve_z = solve_z
        self.fixed_z = float(fixed_z)
        self._pos = anchors.as_tuples()
        self._subsets: dict[tuple[int, ...], _Subset] = {}

    # -- helpers ---------------------------------------------------------------------------

    def as_row(self, i: int) -> tuple[float, float, float]:
        return self._pos[i]

    def min_anchors(self, estimate_offset: bool | None = None) -> int:
        off = self.config.estimate_offset if estimate_offset is None else estimate_offset
        return (3 if self.solve_z else 2) + 1 + (1 if off else 0)

    def _subset(self, idx: Sequence[int]) -> _Subset:
        """Per-subset constants, cached: geometry verdict, anchor rows, linear-init matrix."""
        key = tuple(idx)
        sub = self._subsets.get(key)
        if sub is None:
            sub = _Subset(self, key)
            if len(self._subsets) < 4096:  # subsets of at most 16 anchors: bounded in practice
                self._subsets[key] = sub
        return sub

    def linear_init(self, idx: Sequence[int], d: Sequence[float]) -> tuple[float, float, float] | None:
        """Closed-form start from differences of squared ranges; None if it is singular.

        |p - a_i|^2 = d_i^2 minus its mean over the anchors cancels |p|^2, leaving the linear
        system 2 (a_i - a_mean) . p = c_i - c_mean with c_i = |a_i|^2 - d_i^2, solved by least
        squares: p = M^-1 sum (a_i - a_mean) c_i / 2 (the c_mean term sums to zero) with M the
        anchors' scatter matrix, which depends on the subset only and is cached. Singular for
        coplanar (3D) / collinear (2D) anchors. In 2D, d_i^2 is first reduced by (fixed_z - z_i)^2.
        """
        return self._linear_init(self._subset(idx), d)

    def _linear_init(self, sub: _Subset, d: Sequence[float]) -> tuple[float, float, float] | None:
        if sub.lin is None or len(d) != len(sub.rows):
            return None
        centred, inv, kk = sub.lin
        g0 = g1 = g2 = 0.0
        if self.solve_z:
            for (x, y, z), ki, di in zip(centred, kk, d):
                c = ki - di * di
                g0 += x * c
                g1 += y * c
                g2 += z * c
            i00, i10, i11, i20, i21, i22 = inv
            return (
                0.5 * (i00 * g0 + i10 * g1 + i20 * g2),
                0.5 * (i10 * g0 + i11 * g1 + i21 * g2),
                0.5 * (i20 * g0 + i21 * g1 + i22 * g2),
            )
        zf = self.fixed_z
        for (x, y, z), ki, di in zip(centred, kk, d):  # 2D: the mean's z is 0, z is the anchor's
            # kk holds x^2 + y^2; the height difference to fixed_z (which may change from call
            # to call) reduces the range to its horizontal part here.
            c = ki + (zf - z) * (zf - z) - di * di
            g0 += x * c
            g1 += y * c
        i00, i10, i11 = inv
        return (0.5 * (i00 * g0 + i10 * g1), 0.5 * (i10 * g0 + i11 * g1), self.fixed_z)

    def centroid(self, idx: Sequence[int]) -> tuple[float, float, float]:
        pts = [self._pos[i] for i in idx] or list(self._pos)
        m = len(pts)
        z = sum(p[2] for p in pts) / m if self.solve_z else self.fixed_z
        return (sum(p[0] for p in pts) / m, sum(p[1] for p in pts) / m, z)

    def start_point(self, idx: Sequence[int], d: Sequence[float]) -> tuple[float, float, float]:
        """Where a fix without a prior starts (the configured init)."""
        return self._start_point(self._subset(idx), idx, d)

    def _start_point(self, sub: _Subset, idx: Sequence[int], d: Sequence[float]) -> tuple[float, float, float]:
        init = self.config.init
        if init == "seed":
            s = self.config.start_m
            return (s[0], s[1], s[2] if self.solve_z else self.fixed_z)
        if init == "linear" and len(idx) >= (4 if self.solve_z else 3):
            p = self._linear_init(sub, d)
            if p is not None:
                return p
        return self.centroid(idx)

    # -- the solve -------------------------------------------------------------------------

    def solve(
        self,
        idx: Sequence[int],
        d: Sequence[float],
        sigma: Sequence[float] | None = None,
        start: Sequence[float] | None = None,
        offset_start: float = 0.0,
        *,
        residual: str | None = None,
        loss: str | None = None,
        estimate_offset: bool | None = None,
        tolerance_m: float | None = None,
    ) -> SolverResult:
        """Fix a position from ranges `d[k]` to anchors `idx[k]` (rows of the AnchorSet).

        sigma: per-reading std (weights 1/sigma^2); start: previous fix (warm start) or None to
        use the configured init. Keyword overrides replace the configured choice for one call.
        """
        cfg = self.config
        form = residual or cfg.residual
        loss = loss or cfg.loss
        off = cfg.estimate_offset if estimate_offset is None else estimate_offset
        tol = cfg.tolerance_m if tolerance_m is None else tolerance_m
        m = len(idx)
        dims = 3 if self.solve_z else 2
        n = dims + (1 if off else 0)
        w0 = [1.0] * m if sigma is None else [1.0 / (s * s) for s in sigma]

        if m < self.min_anchors(off):
            return self._unsolved(idx, d, start, offset_start if off else None, 0, INSUFFICIENT)
        sub = self._subset(idx)
        if sub.flat:
            return self._unsolved(idx, d, start, offset_start if off else None, 0, DEGENERATE)

        if start is None:
            px, py, pz = self._start_point(sub, idx, d)
        else:
            px, py, pz = float(start[0]), float(start[1]), float(start[2])
        x0 = [px, py, pz] if self.solve_z else [px, py]
        if off:
            x0.append(float(offset_start))
        rows = sub.rows
        k = cfg.loss_scale_m
        squared = form == "squared"
        if loss == "cauchy" and start is None:
            # Cauchy's loss is not convex: from a cold start, first settle with Huber (convex),
            # then refine; this avoids most of Cauchy's wrong local minima.
            x0 = gauss_newton(_linearize(rows, d, w0, k, "huber", squared, self.solve_z, self.fixed_z, off), x0,
                              tolerance=tol, max_iterations=cfg.max_iterations, measure=dims, bound=_FAR_M).x
        run = gauss_newton(_linearize(rows, d, w0, k, loss, squared, self.solve_z, self.fixed_z, off), x0,
                           tolerance=tol, max_iterations=cfg.max_iterations, measure=dims, bound=_FAR_M)
        if run.status in (SINGULAR, DIVERGED):
            return self._unsolved(idx, d, start, offset_start if off else None, run.iterations, DEGENERATE)
        x = run.x
        res, rw = run.extra
        if squared:
            # Covariance and residuals in metres: the range form at the fix, same weights.
            weights = [w * r for w, r in zip(w0, rw)]
            normal, _, _, (res, _) = _linearize(rows, d, weights, k, "linear", False, self.solve_z, self.fixed_z,
                                                off)(x)
            inv = spd_inverse(normal, n)
        else:
            normal = run.normal
            inv = run.inverse if run.inverse is not None else spd_inverse(normal, n)
        cond = condition_1norm(normal, inv, n) if inv is not None else math.inf
        status = OK if run.status == CONVERGED else MAXITER
        if inv is None or cond > cfg.max_condition:
            return self._result(x, None, res, rw, run.iterations, DEGENERATE, cond)
        return self._result(x, _unpacked(inv, n), res, rw, run.iterations, status, cond)

    def _unsolved(self, idx: Sequence[int], d: Sequence[float], start: Sequence[float] | None,
                  offset: float | None, iterations: int, status: str) -> SolverResult:
        """No fix: the start (or the anchors' centroid) and the residuals there."""
        p = tuple(start) if start is not None else self.centroid(idx)
        x = [float(p[0]), float(p[1]), float(p[2])] if self.solve_z else [float(p[0]), float(p[1])]
        if offset is not None:
            x.append(offset)
        rows = [self._pos[i] for i in idx]
        res = _linearize(rows, d, [1.0] * len(idx), 1.0, "linear", False, self.solve_z, self.fixed_z,
                         offset is not None)(x)[3][0]
        return self._result(x, None, res, [1.0] * len(idx), iterations, status, math.inf)

    def _result(self, x: list[float], cov: np.ndarray | None, res: Sequence[float], rw: Sequence[float],
                iterations: int, status: str, cond: float) -> SolverResult:
        off = len(x) > (3 if self.solve_z else 2)
        pz = x[2] if self.solve_z else self.fixed_z
        return SolverResult(np.array((x[0], x[1], pz)), float(x[-1]) if off else 0.0, cov, np.array(res),
                            np.array(rw, dtype=float), iterations, status, float(cond))


def solve_position(
    anchors: AnchorSet,
    distances: Sequence[float],
    config: SolverConfig | None = None,
    *,
    sigma: Sequence[float] | None = None,
    start: Sequence[float] | None = None,
    solve_z: bool = True,
    fixed_z: float = 1.0,
) -> SolverResult:
    """One-off fix from a range to every anchor of `anchors` (in its order)."""
    solver = GaussNewtonSolver(anchors, config, solve_z=solve_z, fixed_z=fixed_z)
    return solver.solve(list(range(len(anchors))), [float(x) for x in distances], sigma, start)
