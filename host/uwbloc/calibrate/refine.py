"""The full self-localization problem (seed 4.3.3) as a refinement: every unknown coordinate
against every measured pair, weighted least squares (Gauss-Newton, damped where a step would
raise the cost), from the first estimate of `geometry`.

Unknowns: r2's x, y; r3's x; x, y, z of every other anchor (the frame fixes the remaining six
coordinates), and optionally range offsets — antenna-delay errors — in the model
    d_ij = |p_i - p_j| + b_i + b_j,
either one common b for all anchors ("common") or one per anchor ("per-anchor"). Whether the
pairs determine them is `delays`' question; this module reports the covariance it needs.
The iteration is the package's Gauss-Newton loop (estimate/gauss_newton.py), on dense numpy
normal equations."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from uwbloc.estimate.gauss_newton import CONVERGED, Linearization, gauss_newton, solve_dense

OffsetModel = Literal["none", "common", "per-anchor"]


@dataclass(frozen=True)
class Refinement:
    positions: dict[int, np.ndarray]
    offsets_m: dict[int, float]            # b_i per anchor (0 when not estimated)
    offset_std_m: dict[int, float]
    position_std_m: dict[int, np.ndarray]  # per coordinate, from the covariance (0 for fixed ones)
    residuals_m: dict[tuple[int, int], float]  # model - measured
    chi2: float                            # sum of squared weighted residuals
    dof: int                               # pairs - unknowns
    singular_ratio: float                  # smallest / largest singular value of the weighted Jacobian
    iterations: int
    converged: bool
    model: OffsetModel


class _Layout:
    """Where each unknown lives in the parameter vector."""

    def __init__(self, ids: list[int], refs: tuple[int, int, int], model: OffsetModel) -> None:
        self.ids = ids
        self.slots: dict[int, list[tuple[int, int]]] = {}  # anchor -> [(coordinate, parameter)]
        n = 0
        for a in ids:
            coords = [] if a == refs[0] else [0, 1] if a == refs[1] else [0] if a == refs[2] else [0, 1, 2]
            self.slots[a] = [(c, n + i) for i, c in enumerate(coords)]
            n += len(coords)
        self.n_coords = n
        self.offset_index: dict[int, int] = {}
        if model == "common":
            self.offset_index = {a: n for a in ids}
            n += 1
        elif model == "per-anchor":
            self.offset_index = {a: n + i for i, a in enumerate(ids)}
            n += len(ids)
        self.n = n

    def unpack(self, theta: np.ndarray, base: dict[int, np.ndarray]) -> dict[int, np.ndarray]:
        out = {}
        for a in self.ids:
            p = base[a].copy()
            for c, i in self.slots[a]:
                p[c] = theta[i]
            out[a] = p
        return out

    def pack(self, positions: dict[int, np.ndarray]) -> np.ndarray:
        theta = np.zeros(self.n)
        for a in self.ids:
            for c, i in self.slots[a]:
                theta[i] = positions[a][c]
        return theta


def refine(initial: dict[int, np.ndarray], pairs: dict[tuple[int, int], tuple[float, float]],
           refs: tuple[int, int, int], model: OffsetModel = "none", max_iterations: int = 100,
           tol_m: float = 1e-9) -> Refinement:
    """pairs: (i, j) -> (measured distance, its sigma). Anchors without pairs must not be in
    `initial`."""
    ids = sorted(initial)
    lay = _Layout(ids, refs, model)
    keys = sorted(pairs)
    ii = np.array([ids.index(i) for i, _ in keys])
    jj = np.array([ids.index(j) for _, j in keys])
    meas = np.array([pairs[k][0] for k in keys])
    wgt = 1.0 / np.array([pairs[k][1] for k in keys])
    base = {a: np.asarray(initial[a], dtype=float) for a in ids}

    def evaluate(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pos = lay.unpack(theta, base)
        P = np.array([pos[a] for a in ids])
        diff = P[ii] - P[jj]
        dist = np.linalg.norm(diff, axis=1)
        unit = diff / np.maximum(dist, 1e-12)[:, None]
        off = np.zeros(len(keys))
        jac = np.zeros((len(keys), lay.n))
        for row, (i, j) in enumerate(keys):
            for c, p in lay.slots[i]:
                jac[row, p] += unit[row, c]
            for c, p in lay.slots[j]:
                jac[row, p] -= unit[row, c]
            for a in (i, j):
                if a in lay.offset_index:
                    off[row] += theta[lay.offset_index[a]]
                    jac[row, lay.offset_index[a]] += 1.0
        r = (dist + off - meas) * wgt
        return r, jac * wgt[:, None]

    def linearize(x: list[float]) -> Linearization:
        r, jac = evaluate(np.asarray(x))  # r = model - measured
        return jac.T @ jac, (-(jac.T @ r)).tolist(), float(r @ r), None

    run = gauss_newton(linearize, lay.pack(base).tolist(), tolerance=tol_m, max_iterations=max_iterations,
                       solve=solve_dense)
    theta = np.asarray(run.x)
    r, jac = evaluate(theta)
    cost = float(r @ r)
    converged, it = run.status == CONVERGED, run.iterations

    sv = np.linalg.svd(jac, compute_uv=False) if jac.size else np.zeros(1)
    ratio = float(sv.min() / sv.max()) if sv.size and sv.max() > 0 and jac.shape[0] >= lay.n else 0.0
    dof = len(keys) - lay.n
    # Scale the covariance by the fit when there is redundancy: the weights are estimates too.
    scale = max(cost / dof, 1.0) if dof > 0 else 1.0
    std = np.full(lay.n, np.inf)
    if ratio > 1e-10:
        cov = np.linalg.inv(jac.T @ jac) * scale
        std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    pos = lay.unpack(theta, base)
    pos_std = {}
    for a in ids:
        s = np.zeros(3)
        for c, p in lay.slots[a]:
            s[c] = std[p]
        pos_std[a] = s
    offsets = {a: float(theta[i]) for a, i in lay.offset_index.items()}
    offset_std = {a: float(std[i]) for a, i in lay.offset_index.items()}
    P = np.array([pos[a] for a in ids])
    model_d = np.linalg.norm(P[ii] - P[jj], axis=1) + np.array(
        [offsets.get(i, 0.0) + offsets.get(j, 0.0) for i, j in keys])
    residuals = {k: float(m - d) for k, m, d in zip(keys, model_d, meas)}
    return Refinement(pos, {a: offsets.get(a, 0.0) for a in ids}, {a: offset_std.get(a, 0.0) for a in ids},
                      pos_std, residuals, cost, dof, ratio, it, converged, model)
