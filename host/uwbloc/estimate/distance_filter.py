"""Seed eq. 2.16-2.17: a static Kalman filter per anchor distance, vectorised over anchors.

Model x_k+1 = x_k, Q = w I, R = v I, C = I, so the filters are independent scalars. Every poll
is one prediction step (the seed's "per poll" Q); only fresh readings update.
"""
from __future__ import annotations

import numpy as np

from .config import DistanceFilterConfig


class DistanceFilter:
    def __init__(self, n: int, config: DistanceFilterConfig | None = None) -> None:
        self.config = config or DistanceFilterConfig()
        self.x = np.full(n, np.nan)  # filtered distance; NaN until the first reading
        self.p = np.full(n, np.inf)  # its variance

    def reset(self) -> None:
        self.x[:] = np.nan
        self.p[:] = np.inf

    def update(self, z: np.ndarray, fresh: np.ndarray) -> np.ndarray:
        """One poll: predict all, update where `fresh`; returns the filtered distances."""
        w, v = self.config.w, self.config.v
        x, p = self.x, self.p
        p += w  # eq. 2.11 with A = I
        new = fresh & np.isnan(x)
        x[new] = z[new]  # the first reading starts the filter at the measurement noise
        p[new] = v
        upd = fresh & ~new
        k = p[upd] / (p[upd] + v)  # eq. 2.12-2.13, scalar S
        x[upd] += k * (z[upd] - x[upd])  # eq. 2.14
        p[upd] *= 1.0 - k  # eq. 2.15 (Joseph form reduces to this for the optimal scalar gain)
        return x
