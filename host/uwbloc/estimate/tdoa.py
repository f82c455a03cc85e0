"""The TDoA measurement model (docs/tdoa.md): one poll of the tag's TDoA table, the predicted
value and its gradient, the noise covariance of a poll, and the Cramer-Rao bound.

A measurement of pair (a, b) is z = |p - a_b| - |p - a_a| + e: distance to anchor b minus
distance to anchor a (the Crazyflie's estTDOA convention). Its gradient in p is u_b - u_a, the
difference of the unit vectors anchor -> tag.

Noise: a TDoA from the chain of broadcasts (b's packet after a's) is n_T(b) - n_T(a) - n_b(a):
the tag's receive errors of the two packets and b's receive error of a's packet. In a ring of
anchors every packet serves two pairs, as the newer anchor of one and the older of the next, so
pairs with an anchor in common share its packets at the tag: their errors are correlated by
+-share (share = the tag's part of one TDoA's variance, 1/3 when the three terms are alike).
A poll reports each pair's mean over `count` measurements, so a pair's variance is
sigma^2 / count and two pairs share min(count) packets.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..anchors import AnchorSet
from .crlb import CrlbResult
from .types import BatchError


class TdoaBatchError(BatchError):
    """A TdoaBatch is malformed or names an anchor the localizer does not know."""


@dataclass
class TdoaBatch:
    """One poll of the onboard TDoA table: the pairs with new measurements."""

    t: float                  # host time (s) when the last page arrived
    anchor_a: np.ndarray      # (N,) int
    anchor_b: np.ndarray      # (N,) int
    tdoa_m: np.ndarray        # (N,) mean of d(b) - d(a)
    count: np.ndarray         # (N,) measurements in each mean (>= 1)
    measured_t: np.ndarray    # (N,) host time of each mean

    def __len__(self) -> int:
        return len(self.tdoa_m)

    def check(self) -> None:
        n = len(self.tdoa_m)
        if not (len(self.anchor_a) == len(self.anchor_b) == len(self.count) == len(self.measured_t) == n):
            raise TdoaBatchError("batch arrays differ in length")
        if n and (np.any(np.asarray(self.anchor_a) == np.asarray(self.anchor_b)) or np.any(np.asarray(self.count) < 1)):
            raise TdoaBatchError("batch has a pair of one anchor with itself or a count below 1")


def predict(p: np.ndarray, pos_a: np.ndarray, pos_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Predicted TDoA (N,) and its gradient (N, 3) at tag position p (3,) or one position per
    pair (N, 3), for anchor positions pos_a, pos_b (N, 3)."""
    da = p - pos_a
    db = p - pos_b
    ra = np.sqrt(np.einsum("ij,ij->i", da, da))
    rb = np.sqrt(np.einsum("ij,ij->i", db, db))
    ra = np.maximum(ra, 1e-9)
    rb = np.maximum(rb, 1e-9)
    return rb - ra, db / rb[:, None] - da / ra[:, None]


def noise_covariance(anchor_a: np.ndarray, anchor_b: np.ndarray, count: np.ndarray, sigma: float | np.ndarray,
                     share: float) -> np.ndarray:
    """Covariance (N, N) of one poll's pair means (module docstring)."""
    a = np.asarray(anchor_a)
    b = np.asarray(anchor_b)
    n_ = np.asarray(count, dtype=float)
    var = np.broadcast_to(np.asarray(sigma, dtype=float) ** 2, n_.shape)
    r = np.diag(var / n_)
    if share > 0 and len(a) > 1:
        # The tag's receive error of anchor x's packet enters d(b) - d(a) with +1 when x = b
        # and -1 when x = a, whichever of the two was the newer packet (incidence matrix m);
        # two pairs with an anchor in common share its packets, min(count) of them.
        ids, inv = np.unique(np.r_[a, b], return_inverse=True)
        m = np.zeros((len(a), len(ids)))
        rows = np.arange(len(a))
        m[rows, inv[len(a):]] += 1.0
        m[rows, inv[:len(a)]] -= 1.0
        common = m @ m.T
        np.fill_diagonal(common, 0.0)
        sd = np.sqrt(var)
        r += share * common * np.outer(sd, sd) * np.minimum.outer(n_, n_) / np.outer(n_, n_)
    return r


def _fisher(anchors: np.ndarray, p: np.ndarray, rows_a: np.ndarray, rows_b: np.ndarray, r: np.ndarray) -> np.ndarray:
    _, g = predict(p, anchors[rows_a], anchors[rows_b])
    return g.T @ np.linalg.solve(r, g)


def crlb_covariance(anchors: AnchorSet, p: np.ndarray, pairs: list[tuple[int, int]], sigma: float,
                    count: np.ndarray | None = None, share: float = 0.0) -> np.ndarray:
    """Bound on the position covariance from one poll of `pairs` (anchor ids), each the mean of
    `count` TDoAs of std sigma; inf where the pairs cannot fix the position."""
    rows_a = np.array([anchors.index(a) for a, _ in pairs])
    rows_b = np.array([anchors.index(b) for _, b in pairs])
    counts = np.ones(len(pairs)) if count is None else np.asarray(count, dtype=float)
    r = noise_covariance(np.array([a for a, _ in pairs]), np.array([b for _, b in pairs]), counts, sigma, share)
    fisher = _fisher(anchors.positions, np.asarray(p, dtype=float), rows_a, rows_b, r)
    if np.linalg.cond(fisher) > 1e12:
        return np.full((3, 3), np.inf)
    return np.linalg.inv(fisher)


def ring_pairs(anchors: AnchorSet) -> list[tuple[int, int]]:
    """The pairs a tag measures when the anchors transmit in id order: each with its predecessor."""
    ids = sorted(anchors.ids)
    return [(min(ids[k - 1], ids[k]), max(ids[k - 1], ids[k])) for k in range(len(ids))]


def crlb_rmse(anchors: AnchorSet, path: np.ndarray, pairs: list[tuple[int, int]], sigma: float,
              count: np.ndarray | None = None, share: float = 0.0) -> CrlbResult:
    """Per-poll bound along a path (the range bound's TDoA counterpart, same result type);
    gdop is the 3D error per unit TDoA std."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    diag = np.array([np.diag(crlb_covariance(anchors, p, pairs, sigma, count, share)) for p in path])
    g = np.sqrt(diag.sum(axis=1)) / sigma
    mean = diag.mean(axis=0)
    return CrlbResult(rmse_3d=float(np.sqrt(mean.sum())), rmse_x=float(np.sqrt(mean[0])),
                      rmse_y=float(np.sqrt(mean[1])), rmse_z=float(np.sqrt(mean[2])), gdop_mean=float(g.mean()),
                      gdop_max=float(g.max()), sigma=float(sigma))
