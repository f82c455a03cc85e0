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

The loop runs on plain Python floats: for at most 16 anchors and 2-4 unknowns that is several
times faster than numpy, whose per-call overhead dominates arrays this small (see
bench/solver_bench.py). Degenerate geometry is a status, never an exception or a NaN.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..anchors import AnchorSet, flat_dimension
from .config import SolverConfig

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


def _cholesky(a: list[list[float]], n: int) -> list[list[float]] | None:
    """Lower Cholesky factor of a small SPD matrix, None if not positive definite."""
    l = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = a[i][j]
            li, lj = l[i], l[j]
            for k in range(j):
                s -= li[k] * lj[k]
            if i == j:
                if s <= 1e-300:
                    return None
                li[i] = math.sqrt(s)
            else:
                li[j] = s / lj[j]
    return l


def _chol_solve(l: list[list[float]], b: list[float], n: int) -> list[float]:
    y = [0.0] * n
    for i in range(n):
        s = b[i]
        li = l[i]
        for k in range(i):
            s -= li[k] * y[k]
        y[i] = s / li[i]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= l[k][i] * x[k]
        x[i] = s / l[i][i]
    return x


def _inverse_and_condition(a: list[list[float]], n: int) -> tuple[list[list[float]] | None, float]:
    l = _cholesky(a, n)
    if l is None:
        return None, math.inf
    cols = [_chol_solve(l, [1.0 if r == c else 0.0 for r in range(n)], n) for c in range(n)]
    inv = [[cols[c][r] for c in range(n)] for r in range(n)]
    norm_a = max(sum(abs(a[r][c]) for r in range(n)) for c in range(n))
    norm_inv = max(sum(abs(inv[r][c]) for r in range(n)) for c in range(n))
    return inv, norm_a * norm_inv


def _inv3(a00: float, a10: float, a11: float, a20: float, a21: float, a22: float):  # noqa: ANN202
    """Inverse of a symmetric positive definite 3x3 (lower triangle given) by cofactors, as
    its lower triangle; None when singular. Closed form: far cheaper than a general solve."""
    c00 = a11 * a22 - a21 * a21
    c10 = a21 * a20 - a10 * a22
    c20 = a10 * a21 - a11 * a20
    det = a00 * c00 + a10 * c10 + a20 * c20
    if not det > 0.0:
        return None
    inv_det = 1.0 / det
    return (
        c00 * inv_det,
        c10 * inv_det,
        (a00 * a22 - a20 * a20) * inv_det,
        c20 * inv_det,
        (a20 * a10 - a00 * a21) * inv_det,
        (a00 * a11 - a10 * a10) * inv_det,
    )


def _cond3(a: tuple, inv: tuple) -> float:  # noqa: ANN001
    """1-norm condition number ||A||_1 ||A^-1||_1 of a symmetric 3x3 given as lower triangles."""
    a00, a10, a11, a20, a21, a22 = map(abs, a)
    i00, i10, i11, i20, i21, i22 = map(abs, inv)
    return max(a00 + a10 + a20, a10 + a11 + a21, a20 + a21 + a22) * max(
        i00 + i10 + i20, i10 + i11 + i21, i20 + i21 + i22)


def _gn_range3(rows, d, w0, px, py, pz, k, loss, max_it, tol):  # noqa: ANN001, ANN202
    """The hot path: 3D, range residuals, no offset. Everything inlined on floats.

    Stops when a step is below `tol`, or when the contraction of the last two steps says the
    remaining distance to the fixed point is below it (GN converges linearly with a rate ~
    residual / range, so this saves the last, confirming iteration). A step that raises the
    (robust) cost is halved: plain GN oscillates close to an anchor, where the range's
    curvature is large. Returns the fix, iterations, converged flag (None = singular), the
    inverse and the normal matrix at the last linearization, and residuals / robust weights
    there (within `tol` of the fix).
    """
    m = len(rows)
    robust = loss != "linear"
    cauchy = loss == "cauchy"
    inv_k = 1.0 / k
    k2 = k * k
    res = [0.0] * m
    rw = [1.0] * m
    sqrt = math.sqrt
    log1p = math.log1p
    tol2 = tol * tol
    prev2 = math.inf
    inv = normal = None
    best = math.inf
    ox, oy, oz = px, py, pz
    t0 = t1 = t2 = 0.0
    frac = 1.0
    res_best, rw_best = res, rw  # replaced at the first (always accepted) evaluation
    for it in range(1, max_it + 1):
        a00 = a10 = a11 = a20 = a21 = a22 = g0 = g1 = g2 = cost = 0.0
        j = 0
        for (ax, ay, az), dj, wj in zip(rows, d, w0):
            dx = px - ax
            dy = py - ay
            dz = pz - az
            rng = sqrt(dx * dx + dy * dy + dz * dz)
            if rng < 1e-9:
                rng = 1e-9  # on top of an anchor: direction undefined, keep it finite
            r = dj - rng
            res[j] = r
            if robust:
                u = (r if r > 0.0 else -r) * inv_k
                if cauchy:
                    u2 = u * u
                    rwj = 1.0 / (1.0 + u2)
                    cost += wj * k2 * log1p(u2)
                elif u <= 1.0:
                    rwj = 1.0
                    cost += wj * r * r
                else:
                    rwj = 1.0 / u
                    cost += wj * k2 * (2.0 * u - 1.0)
                rw[j] = rwj
                wj *= rwj
            else:
                cost += wj * r * r
            j += 1
            inv_r = 1.0 / rng
            ux = dx * inv_r
            uy = dy * inv_r
            uz = dz * inv_r
            wx = wj * ux
            wy = wj * uy
            wz = wj * uz
            a00 += wx * ux
            a10 += wy * ux
            a11 += wy * uy
            a20 += wz * ux
            a21 += wz * uy
            a22 += wz * uz
            g0 += wx * r
            g1 += wy * r
            g2 += wz * r
        if cost > best * (1.0 + 1e-12):
            # The step overshot: retry half of it from where it started.
            frac *= 0.5
            if frac < 0.015:
                return ox, oy, oz, it, False, inv, normal, res_best, rw_best
            px = ox + frac * t0
            py = oy + frac * t1
            pz = oz + frac * t2
            prev2 = math.inf
            continue
        best = cost
        frac = 1.0
        ox, oy, oz = px, py, pz
        inv = _inv3(a00, a10, a11, a20, a21, a22)
        if inv is None:
            return px, py, pz, it, None, None, None, res, rw
        normal = (a00, a10, a11, a20, a21, a22)
        res_best = res[:]
        rw_best = rw[:]
        i00, i10, i11, i20, i21, i22 = inv
        t0 = i00 * g0 + i10 * g1 + i20 * g2
        t1 = i10 * g0 + i11 * g1 + i21 * g2
        t2 = i20 * g0 + i21 * g1 + i22 * g2
        px += t0
        py += t1
        pz += t2
        step2 = t0 * t0 + t1 * t1 + t2 * t2
        if step2 < tol2:
            return px, py, pz, it, True, inv, normal, res, rw
        if step2 < 0.25 * prev2 < math.inf:
            # contraction rate q = |s|/|s_prev|; what is left is about |s| q / (1 - q)
            q = sqrt(step2 / prev2)
            if step2 * q * q < tol2 * (1.0 - q) * (1.0 - q):
                return px, py, pz, it, True, inv, normal, res, rw
        if not (abs(px) + abs(py) + abs(pz) < _FAR_M):  # also catches NaN
            return px, py, pz, it, None, None, None, res, rw
        prev2 = step2
    return px, py, pz, max_it, False, inv, normal, res, rw


class _Subset:
    """Constants of one subset of anchors (see GaussNewtonSolver._subset)."""

    __slots__ = ("flat", "rows", "lin")

    def __init__(self, solver: "GaussNewtonSolver", key: tuple[int, ...]) -> None:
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
        self.lin = (tuple(float(v) for v in mean), tuple(float(v) for v in tri), kk)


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

    def _subset(self, idx: Sequence[int]) -> "_Subset":
        """Per-subset constants, cached: geometry verdict, anchor rows, linear-init matrix."""
        key = tuple(idx)
        sub = self._subsets.get(key)
        if sub is None:
            sub = _Subset(self, key)
            if len(self._subsets) < 4096:  # subsets of at most 16 anchors: bounded in practice
                self._subsets[key] = sub
        return sub

    def _flat(self, idx: Sequence[int]) -> bool:
        """True when the used anchors cannot fix the solved dimensions (coplanar / collinear)."""
        return self._subset(idx).flat

    def linear_init(self, idx: Sequence[int], d: Sequence[float]) -> tuple[float, float, float] | None:
        """Closed-form start from differences of squared ranges; None if it is singular.

        |p - a_i|^2 = d_i^2 minus its mean over the anchors cancels |p|^2, leaving the linear
        system 2 (a_i - a_mean) . p = c_i - c_mean with c_i = |a_i|^2 - d_i^2, solved by least
        squares: p = M^-1 sum (a_i - a_mean) (c_i - c_mean) / 2 with M the anchors' scatter
        matrix, which depends on the subset only and is cached. Singular for coplanar (3D) /
        collinear (2D) anchors. In 2D, d_i^2 is first reduced by (fixed_z - z_i)^2.
        """
        sub = self._subset(idx)
        if sub.lin is None or len(d) != len(sub.rows):
            return None
        (mx, my, mz), inv, kk = sub.lin
        sc = sx = sy = sz = 0.0
        zf = self.fixed_z
        solve_z = self.solve_z
        for (x, y, z), ki, di in zip(sub.rows, kk, d):
            # 2D: kk holds x^2 + y^2; the height difference to fixed_z (which may change from
            # call to call) reduces the range to its horizontal part here.
            c = ki - di * di if solve_z else ki + (zf - z) * (zf - z) - di * di
            sc += c
            sx += x * c
            sy += y * c
            sz += z * c
        g0 = sx - mx * sc
        g1 = sy - my * sc
        if self.solve_z:
            g2 = sz - mz * sc
            i00, i10, i11, i20, i21, i22 = inv
            return (
                0.5 * (i00 * g0 + i10 * g1 + i20 * g2),
                0.5 * (i10 * g0 + i11 * g1 + i21 * g2),
                0.5 * (i20 * g0 + i21 * g1 + i22 * g2),
            )
        i00, i10, i11 = inv
        return (0.5 * (i00 * g0 + i10 * g1), 0.5 * (i10 * g0 + i11 * g1), self.fixed_z)

    def centroid(self, idx: Sequence[int]) -> tuple[float, float, float]:
        pts = [self._pos[i] for i in idx] or list(self._pos)
        m = len(pts)
        z = sum(p[2] for p in pts) / m if self.solve_z else self.fixed_z
        return (sum(p[0] for p in pts) / m, sum(p[1] for p in pts) / m, z)

    def start_point(self, idx: Sequence[int], d: Sequence[float]) -> tuple[float, float, float]:
        init = self.config.init
        if init == "seed":
            s = self.config.start_m
            return (s[0], s[1], s[2] if self.solve_z else self.fixed_z)
        if init == "linear" and len(idx) >= (4 if self.solve_z else 3):
            p = self.linear_init(idx, d)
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
            p = tuple(start) if start is not None else self.centroid(idx)
            return self._result(p, offset_start if off else 0.0, None, idx, d, [1.0] * m, 0, INSUFFICIENT, math.inf)
        if self._flat(idx):
            p = tuple(start) if start is not None else self.centroid(idx)
            return self._result(p, offset_start if off else 0.0, None, idx, d, [1.0] * m, 0, DEGENERATE, math.inf)

        if start is None:
            px, py, pz = self.start_point(idx, d)
        else:
            px, py, pz = float(start[0]), float(start[1]), float(start[2])
        if not self.solve_z:
            pz = self.fixed_z
        b = float(offset_start) if off else 0.0
        rows = self._subset(idx).rows
        if dims == 3 and not off and form == "range":
            return self._solve_fast(rows, idx, d, w0, px, py, pz, loss, tol, start)
        squared = form == "squared"
        k = cfg.loss_scale_m
        robust = loss != "linear"
        cauchy = loss == "cauchy"
        w = list(w0)
        rw = [1.0] * m
        status = MAXITER
        it = 0
        for it in range(1, cfg.max_iterations + 1):
            # Accumulate G^T W G (lower triangle) and G^T W r in plain floats.
            a00 = a10 = a11 = a20 = a21 = a22 = 0.0
            a30 = a31 = a32 = a33 = 0.0
            g0 = g1 = g2 = g3 = 0.0
            for j in range(m):
                ax, ay, az = rows[j]
                dx = px - ax
                dy = py - ay
                dz = pz - az
                rng = math.sqrt(dx * dx + dy * dy + dz * dz)
                if rng < 1e-9:
                    rng = 1e-9  # on top of an anchor: direction undefined, keep it finite
                dj = d[j]
                if squared:
                    db = dj - b
                    r = db * db - rng * rng
                    gx, gy, gz, gb = 2.0 * dx, 2.0 * dy, 2.0 * dz, 2.0 * db
                    scale = 2.0 * (db if db > 0.1 else 0.1) * k  # r ~ 2 d eps: loss scale in m^2
                else:
                    r = dj - rng - b
                    inv = 1.0 / rng
                    gx, gy, gz, gb = dx * inv, dy * inv, dz * inv, 1.0
                    scale = k
                if robust:
                    u = abs(r) / scale
                    if cauchy:
                        rwj = 1.0 / (1.0 + u * u)
                    else:
                        rwj = 1.0 if u <= 1.0 else 1.0 / u
                    rw[j] = rwj
                    wj = w0[j] * rwj
                else:
                    wj = w0[j]
                w[j] = wj
                wgx, wgy, wgz = wj * gx, wj * gy, wj * gz
                a00 += wgx * gx
                a10 += wgy * gx
                a11 += wgy * gy
                g0 += wgx * r
                g1 += wgy * r
                if dims == 3:
                    a20 += wgz * gx
                    a21 += wgz * gy
                    a22 += wgz * gz
                    g2 += wgz * r
                if off:
                    wgb = wj * gb
                    a30 += wgb * gx
                    a31 += wgb * gy
                    a32 += wgb * gz
                    a33 += wgb * gb
                    g3 += wgb * r
            if dims == 3:
                if off:
                    amat = [[a00, a10, a20, a30], [a10, a11, a21, a31], [a20, a21, a22, a32], [a30, a31, a32, a33]]
                    rhs = [g0, g1, g2, g3]
                else:
                    amat = [[a00, a10, a20], [a10, a11, a21], [a20, a21, a22]]
                    rhs = [g0, g1, g2]
            else:
                if off:
                    amat = [[a00, a10, a30], [a10, a11, a31], [a30, a31, a33]]
                    rhs = [g0, g1, g3]
                else:
                    amat = [[a00, a10], [a10, a11]]
                    rhs = [g0, g1]
            l = _cholesky(amat, n)
            if l is None:
                # Singular at this iterate (e.g. started on an anchor's plane): damp once, the
                # final verdict on degeneracy comes from the undamped matrix at the solution.
                mu = 1e-6 * (sum(amat[i][i] for i in range(n)) + 1e-12)
                damped = [[amat[r][c] + (mu if r == c else 0.0) for c in range(n)] for r in range(n)]
                l = _cholesky(damped, n)
                if l is None:
                    status = DEGENERATE
                    break
            step = _chol_solve(l, rhs, n)
            px += step[0]
            py += step[1]
            if dims == 3:
                pz += step[2]
            if off:
                b += step[n - 1]
            if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz) and math.isfinite(b)) or (
                abs(px) + abs(py) + abs(pz) > _FAR_M
            ):
                status = DEGENERATE
                break
            move2 = step[0] * step[0] + step[1] * step[1] + (step[2] * step[2] if dims == 3 else 0.0)
            if move2 < tol * tol:
                status = OK
                break
        if status == DEGENERATE:
            p = tuple(start) if start is not None else self.centroid(idx)
            return self._result(p, offset_start if off else 0.0, None, idx, d, [1.0] * m, it, DEGENERATE, math.inf)
        return self._result((px, py, pz), b, w, idx, d, rw, it, status, None, off)

    def _solve_fast(self, rows, idx, d, w0, px, py, pz, loss, tol, start) -> SolverResult:  # noqa: ANN001
        cfg = self.config
        if loss == "cauchy" and start is None:
            # Cauchy's loss is not convex: from a cold start, first settle with Huber (convex),
            # then refine; this avoids most of Cauchy's wrong local minima.
            px, py, pz, *_ = _gn_range3(rows, d, w0, px, py, pz, cfg.loss_scale_m, "huber", cfg.max_iterations, tol)
        px, py, pz, it, converged, inv, normal, res, rw = _gn_range3(
            rows, d, w0, px, py, pz, cfg.loss_scale_m, loss, cfg.max_iterations, tol
        )
        cond = _cond3(normal, inv) if inv is not None else math.inf
        if converged is None or inv is None or cond > cfg.max_condition:
            if converged is None:
                px, py, pz = tuple(start) if start is not None else self.centroid(idx)
            return SolverResult(np.array((px, py, pz)), 0.0, None, np.array(res), np.array(rw), it, DEGENERATE,
                                float(cond))
        i00, i10, i11, i20, i21, i22 = inv
        cov = np.array(((i00, i10, i20), (i10, i11, i21), (i20, i21, i22)))
        return SolverResult(np.array((px, py, pz)), 0.0, cov, np.array(res), np.array(rw), it,
                            OK if converged else MAXITER, float(cond))

    def _result(self, p, b, w, idx, d, rw, it, status, cond, off=False) -> SolverResult:  # noqa: ANN001
        """Residuals, and covariance/condition from the range-form Jacobian at the fix."""
        px, py, pz = float(p[0]), float(p[1]), float(p[2])
        pos = self._pos
        res = []
        units = []
        for i, dj in zip(idx, d):
            ax, ay, az = pos[i]
            dx, dy, dz = px - ax, py - ay, pz - az
            rng = math.sqrt(dx * dx + dy * dy + dz * dz) or 1e-9
            res.append(dj - rng - b)
            units.append((dx / rng, dy / rng, dz / rng))
        cov = None
        if w is not None:
            dims = 3 if self.solve_z else 2
            n = dims + (1 if off else 0)
            amat = [[0.0] * n for _ in range(n)]
            for wj, u in zip(w, units):
                row = list(u[:dims]) + ([1.0] if off else [])
                for r in range(n):
                    wr = wj * row[r]
                    ar = amat[r]
                    for c in range(n):
                        ar[c] += wr * row[c]
            inv, cond = _inverse_and_condition(amat, n)
            if inv is None or cond > self.config.max_condition:
                status = DEGENERATE
            else:
                cov = np.array(inv)
        return SolverResult(
            position=np.array((px, py, pz)),
            offset_m=float(b),
            covariance=cov,
            residuals_m=np.array(res),
            weights=np.array(rw, dtype=float),
            iterations=it,
            status=status,
            condition=float(cond) if cond is not None else math.inf,
        )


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
