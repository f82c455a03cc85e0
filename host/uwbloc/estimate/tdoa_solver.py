"""A position from one poll of TDoA pairs, without a prior: a closed-form start and a
multi-start Gauss-Newton refinement (the first fix of a track, and its restarts).

Closed form: the pairs are first turned into differences o_i = d_i - d_r against one reference
anchor r (least squares over the pair graph, so chains like 1-2, 2-3, ... work as well as
stars). Squaring |p - a_i| = o_i + d_r and subtracting the reference's equation gives
    2 (a_i - a_r) . p + 2 o_i d_r = |a_i|^2 - |a_r|^2 - o_i^2,
linear in (p, d_r) (the spherical-interpolation solution; Smith and Abel 1987): five anchors or
more fix it. Hyperboloids can meet twice, so Gauss-Newton also starts from the anchors'
centroid and from points around it, and the fit with the lowest weighted residual wins, the one
inside the anchors' box on a tie.
"""
from __future__ import annotations

import numpy as np

from ..anchors import AnchorSet
from .solver import DEGENERATE, INSUFFICIENT, MAXITER, OK, SolverResult
from .tdoa import predict

_TIE = 1.0  # chi-square units within which two fits are equally good
_MAX_COND = 1e8


def _offsets(rows_a: np.ndarray, rows_b: np.ndarray, z: np.ndarray, w: np.ndarray, ref: int,
             anchors: list[int]) -> np.ndarray | None:
    """d_i - d_ref for every anchor in `anchors` (rows), from weighted pair differences."""
    idx = {a: k for k, a in enumerate(anchors)}
    m = np.zeros((len(z), len(anchors)))
    m[np.arange(len(z)), [idx[a] for a in rows_b.tolist()]] = 1.0
    m[np.arange(len(z)), [idx[a] for a in rows_a.tolist()]] -= 1.0
    keep = [k for k, a in enumerate(anchors) if a != ref]
    m = m[:, keep]
    sw = np.sqrt(w)
    sol, _, rank, _ = np.linalg.lstsq(m * sw[:, None], z * sw, rcond=None)
    if rank < len(keep):
        return None  # the pairs do not connect every anchor
    out = np.zeros(len(anchors))
    out[keep] = sol
    return out


def closed_form(positions: np.ndarray, rows_a: np.ndarray, rows_b: np.ndarray, z: np.ndarray,
                w: np.ndarray) -> np.ndarray | None:
    """Spherical-interpolation start (module docstring); None when it cannot be formed."""
    anchors = sorted(set(rows_a.tolist()) | set(rows_b.tolist()))
    if len(anchors) < 5:
        return None
    ref = max(anchors, key=lambda a: int(np.sum(rows_a == a) + np.sum(rows_b == a)))
    o = _offsets(rows_a, rows_b, z, w, ref, anchors)
    if o is None:
        return None
    ar = positions[ref]
    others = [k for k, a in enumerate(anchors) if a != ref]
    ai = positions[[anchors[k] for k in others]]
    oi = o[others]
    m = np.c_[2 * (ai - ar), 2 * oi]
    rhs = np.sum(ai * ai, axis=1) - ar @ ar - oi * oi
    sol, _, rank, _ = np.linalg.lstsq(m, rhs, rcond=None)
    if rank < 4 or not np.all(np.isfinite(sol)):
        return None
    return np.asarray(sol[:3])


def _gauss_newton(positions: np.ndarray, rows_a: np.ndarray, rows_b: np.ndarray, z: np.ndarray,
                  w: np.ndarray, p0: np.ndarray, iterations: int = 20,
                  tol: float = 1e-5) -> tuple[np.ndarray, float, bool, int]:
    p = np.array(p0, dtype=float)
    pa, pb = positions[rows_a], positions[rows_b]
    for k in range(iterations):
        h, g = predict(p, pa, pb)
        r = z - h
        jtw = g.T * w
        a = jtw @ g
        if np.linalg.cond(a) > _MAX_COND:
            return p, float(np.sum(w * r * r)), False, k
        step = np.linalg.solve(a, jtw @ r)
        # a step longer than the room is a jump onto another branch: limit it
        norm = float(np.linalg.norm(step))
        if norm > 2.0:
            step *= 2.0 / norm
        p = p + step
        if norm < tol:
            h, _ = predict(p, pa, pb)
            return p, float(np.sum(w * (z - h) ** 2)), True, k + 1
    h, _ = predict(p, pa, pb)
    return p, float(np.sum(w * (z - h) ** 2)), False, iterations


def solve(anchors: AnchorSet, anchor_a: np.ndarray, anchor_b: np.ndarray, z: np.ndarray, r: np.ndarray,
          start: np.ndarray | None = None) -> SolverResult:
    """Best position for pairs (ids) with values z and noise covariance r (N, N). The result's
    covariance is the position's (3, 3); residuals are z minus the predicted values."""
    n = len(z)
    rows_a = np.array([anchors.index(int(a)) for a in anchor_a], dtype=int)
    rows_b = np.array([anchors.index(int(b)) for b in anchor_b], dtype=int)
    used = sorted(set(rows_a.tolist()) | set(rows_b.tolist()))
    if n < 3 or len(used) < 4:
        return SolverResult(np.zeros(3), 0.0, None, np.full(n, np.nan), np.zeros(n), 0, INSUFFICIENT, np.inf)
    pos = anchors.positions
    # Whitening with the full covariance: r = L L^T, solve on L^-1 z.
    try:
        chol = np.linalg.cholesky(r)
    except np.linalg.LinAlgError:
        chol = np.diag(np.sqrt(np.diag(r)))
    w_diag = 1.0 / np.diag(r)
    centre = pos[used].mean(axis=0)
    lo, hi = pos[used].min(axis=0) - 0.5, pos[used].max(axis=0) + 0.5
    starts = [] if start is None else [np.asarray(start, dtype=float)]
    cf = closed_form(pos, rows_a, rows_b, z, w_diag)
    if cf is not None:
        starts.append(cf)
    span = np.maximum(hi - lo, 1.0) / 4
    starts.append(centre)
    starts += [centre + span * np.array(s) for s in
               ((1, 1, 1), (1, 1, -1), (1, -1, 1), (1, -1, -1), (-1, 1, 1), (-1, 1, -1), (-1, -1, 1), (-1, -1, -1))]
    fits = []
    for s in starts:
        p, cost, converged, its = _gauss_newton(pos, rows_a, rows_b, z, w_diag, s)
        fits.append((cost, not bool(np.all(p >= lo) & np.all(p <= hi)), p, converged, its))
    least = min(f[0] for f in fits)
    _, _, p, converged, its = min((f for f in fits if f[0] <= least + _TIE), key=lambda f: (f[1], f[0]))
    h, g = predict(p, pos[rows_a], pos[rows_b])
    gw = np.linalg.solve(chol, g)
    fisher = gw.T @ gw
    cond = float(np.linalg.cond(fisher))
    cov = np.linalg.inv(fisher) if cond < _MAX_COND else None
    status = DEGENERATE if cov is None else (OK if converged else MAXITER)
    return SolverResult(p, 0.0, cov, z - h, np.ones(n), its, status, cond)
