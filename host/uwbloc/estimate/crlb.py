"""Cramer-Rao bound of a range fix and GDOP (Kay, Fundamentals of Statistical Signal Processing I).

For independent ranges of std sigma_i, any unbiased estimator from ONE snapshot (one reading
per anchor) has Cov(p) >= (H^T W H)^-1 with rows of H the unit vectors anchor -> tag and W =
diag(1/sigma_i^2); for equal sigma that is sigma^2 (H^T H)^-1 and GDOP = sqrt(trace((H^T
H)^-1)). A filter that combines many polls (and a motion model) can and should beat this per-fix
bound; report filtered results against it as "x times the single-fix bound", not as a violation.
With a common range offset as an extra unknown, H gets a column of ones.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..anchors import AnchorSet


def _h(anchors: AnchorSet | np.ndarray, p: np.ndarray, offset: bool, solve_z: bool = True) -> np.ndarray:
    pos = anchors.positions if isinstance(anchors, AnchorSet) else np.asarray(anchors, dtype=float)
    diff = np.asarray(p, dtype=float) - pos
    h = diff / np.linalg.norm(diff, axis=1)[:, None]
    if not solve_z:
        h = h[:, :2]
    if offset:
        h = np.c_[h, np.ones(len(h))]
    rows: np.ndarray = h
    return rows


def crlb_covariance(anchors: AnchorSet | np.ndarray, p: np.ndarray, sigma: float | np.ndarray,
                    offset: bool = False, solve_z: bool = True) -> np.ndarray:
    """Bound on the covariance of [x, y, (z), (offset)] at tag position p; inf if singular."""
    h = _h(anchors, p, offset, solve_z)
    w = 1.0 / np.broadcast_to(np.asarray(sigma, dtype=float), (len(h),)) ** 2
    fisher = h.T @ (h * w[:, None])
    try:
        if np.linalg.cond(fisher) > 1e12:
            raise np.linalg.LinAlgError
        return np.linalg.inv(fisher)
    except np.linalg.LinAlgError:
        return np.full((h.shape[1], h.shape[1]), np.inf)


def gdop(anchors: AnchorSet | np.ndarray, p: np.ndarray, offset: bool = False) -> float:
    """sqrt(trace((H^T H)^-1)) over the position unknowns: 3D error std per unit range std."""
    cov = crlb_covariance(anchors, p, 1.0, offset)
    return float(np.sqrt(np.trace(cov[:3, :3])))


@dataclass(frozen=True)
class CrlbResult:
    """Per-fix bound along a path: RMSE of the best unbiased single-snapshot estimator."""

    rmse_3d: float
    rmse_x: float
    rmse_y: float
    rmse_z: float
    gdop_mean: float
    gdop_max: float
    sigma: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "rmse_m": {"x": self.rmse_x, "y": self.rmse_y, "z": self.rmse_z, "3d": self.rmse_3d},
            "gdop_mean": self.gdop_mean,
            "gdop_max": self.gdop_max,
            "sigma_m": self.sigma,
            "note": "single-fix bound (one reading per anchor); filters over many polls may beat it",
        }


def crlb_rmse(anchors: AnchorSet, path: np.ndarray, sigma: float, offset: bool = False) -> CrlbResult:
    """sqrt(mean over the path of trace(Cov)) and per-axis figures, for range std `sigma`."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    diag = np.array([np.diag(crlb_covariance(anchors, p, sigma, offset))[:3] for p in path])
    g = np.sqrt(diag.sum(axis=1)) / sigma
    mean = diag.mean(axis=0)
    return CrlbResult(
        rmse_3d=float(np.sqrt(mean.sum())),
        rmse_x=float(np.sqrt(mean[0])),
        rmse_y=float(np.sqrt(mean[1])),
        rmse_z=float(np.sqrt(mean[2])),
        gdop_mean=float(g.mean()),
        gdop_max=float(g.max()),
        sigma=float(sigma),
    )
