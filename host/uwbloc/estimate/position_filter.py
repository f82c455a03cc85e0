"""Filters on the solver's fixes: the seed's static model (eq. 2.18) and constant velocity.

Both keep the axes independent (C' = I, R' = v' I, isotropic Q), so one scalar or one 2x2
covariance serves all three axes: a few float operations instead of 3x3 / 6x6 matrices.
"""
from __future__ import annotations

import numpy as np

from .config import PositionFilterConfig


class StaticPositionFilter:
    """Seed eq. 2.18: x_k+1 = x_k, Q' = w' I per poll, R' = v' I."""

    def __init__(self, config: PositionFilterConfig | None = None) -> None:
        self.config = config or PositionFilterConfig()
        self.x: np.ndarray | None = None
        self.p = 0.0

    def reset(self) -> None:
        self.x = None

    def update(self, z: np.ndarray, t: float) -> np.ndarray:  # noqa: ARG002 - same call as CV
        w, v = self.config.w, self.config.v
        if self.x is None:
            self.x = np.array(z, dtype=float)
            self.p = v
            return self.x.copy()
        p = self.p + w
        k = p / (p + v)
        self.x = self.x + k * (z - self.x)
        self.p = (1.0 - k) * p
        return self.x.copy()

    def predict(self, t: float) -> tuple[np.ndarray, None]:  # noqa: ARG002 - static: no motion
        assert self.x is not None
        return self.x.copy(), None

    @property
    def covariance(self) -> np.ndarray:
        return np.eye(3) * self.p


class CvPositionFilter:
    """Constant velocity per axis: state [p, v], white acceleration of density q (m^2/s^3)."""

    def __init__(self, config: PositionFilterConfig | None = None) -> None:
        self.config = config or PositionFilterConfig()
        self.x: np.ndarray | None = None  # (3,)
        self.v = np.zeros(3)
        self.t = 0.0
        self.pp = self.pv = self.vv = 0.0  # shared 2x2 covariance [[pp, pv], [pv, vv]]

    def reset(self) -> None:
        self.x = None

    def _predicted(self, dt: float) -> tuple[float, float, float]:
        q = self.config.accel_noise
        pp = self.pp + 2.0 * dt * self.pv + dt * dt * self.vv + q * dt**3 / 3.0
        pv = self.pv + dt * self.vv + q * dt * dt / 2.0
        vv = self.vv + q * dt
        return pp, pv, vv

    def update(self, z: np.ndarray, t: float) -> np.ndarray:
        r = self.config.v
        if self.x is None:
            self.x = np.array(z, dtype=float)
            self.v = np.zeros(3)
            self.t = t
            # unknown velocity: 1 m/s prior, a drone's typical speed scale
            self.pp, self.pv, self.vv = r, 0.0, 1.0
            return self.x.copy()
        dt = max(t - self.t, 0.0)
        pp, pv, vv = self._predicted(dt)
        x = self.x + dt * self.v
        s = pp + r
        kp, kv = pp / s, pv / s
        innov = z - x
        self.x = x + kp * innov
        self.v = self.v + kv * innov
        self.pp, self.pv, self.vv = (1.0 - kp) * pp, (1.0 - kp) * pv, vv - kv * pv
        self.t = t
        return self.x.copy()

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        assert self.x is not None
        dt = t - self.t
        return self.x + dt * self.v, self.v.copy()

    def covariance_at(self, t: float) -> np.ndarray:
        pp, _, _ = self._predicted(max(t - self.t, 0.0))
        return np.eye(3) * pp
