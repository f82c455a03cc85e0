"""A constant-velocity EKF on TDoA pairs: position and velocity, one batch update per poll.

Each poll's pairs are taken at their own times t_i <= t_ref (the newest): pair i is modelled as
    z_i = |p + dt_i v - a_b| - |p + dt_i v - a_a| + e_i,   H_i = [g_i, dt_i g_i],
g_i the TDoA gradient (tdoa.py), e ~ N(0, R) with R the poll's covariance (pairs sharing an
anchor are correlated). Robustness against NLOS (a blocked anchor delays its packets at the tag,
biasing every pair it is in): each pair's innovation is normalised by its predicted std; beyond
`gate_sigma` the pair is dropped, beyond `huber_k` its variance is inflated by |nu| / k (the
Huber M-estimator as an iteratively reweighted update; Bitcraze's robust TDoA update does the
same on the Crazyflie). The update uses Joseph's form so P stays symmetric and positive.
"""
from __future__ import annotations

import math

import numpy as np

from .tdoa import predict
from .tdoa_config import TdoaConfig

# index pairs of the position-velocity blocks of the 6-state: (x, vx), (y, vy), (z, vz)
_P = np.arange(3)
_V = np.arange(3, 6)


class TdoaEkf:
    def __init__(self, anchor_positions: np.ndarray, config: TdoaConfig) -> None:
        self.cfg = config
        self.anchors = np.asarray(anchor_positions, dtype=float)
        self.x = np.zeros(6)
        self.p = np.eye(6)
        self.t = 0.0
        self.initialized = False
        self.last_accept_t = -math.inf
        self.rejecting = 0

    def init(self, position: np.ndarray, pos_cov: np.ndarray, t: float) -> None:
        self.x = np.r_[np.asarray(position, dtype=float)[:3], np.zeros(3)]
        self.p = np.zeros((6, 6))
        self.p[:3, :3] = np.asarray(pos_cov, dtype=float)
        self.p[3:, 3:] = np.eye(3) * self.cfg.init_velocity_std ** 2
        self.t = float(t)
        self.initialized = True
        self.last_accept_t = float(t)
        self.rejecting = 0

    def reset(self) -> None:
        self.initialized = False

    def _transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        f = np.eye(6)
        f[_P, _V] = dt
        q = self.cfg.accel_noise
        qm = np.zeros((6, 6))
        qm[_P, _P] = q * dt ** 3 / 3
        qm[_P, _V] = qm[_V, _P] = q * dt ** 2 / 2
        qm[_V, _V] = q * dt
        return f, qm

    def _predict(self, dt: float) -> None:
        if dt <= 0:
            return
        f, q = self._transition(dt)
        self.x = f @ self.x
        self.p = f @ self.p @ f.T + q
        self.t += dt

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and position covariance at t (no update)."""
        x, p = self.x, self.p
        dt = t - self.t
        if dt > 0:
            f, q = self._transition(dt)
            x, p = f @ x, f @ p @ f.T + q
        return x[:3].copy(), x[3:].copy(), p[:3, :3].copy()

    def position_std(self, t: float | None = None) -> float:
        cov = self.predict(t)[2] if t is not None and t > self.t else self.p[:3, :3]
        return math.sqrt(max(float(np.trace(cov)), 0.0))

    def update(self, rows_a: np.ndarray, rows_b: np.ndarray, z: np.ndarray, t_meas: np.ndarray,
               r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One poll. Returns (used (N,) bool, residuals z - predicted after the update (N,))."""
        n = len(z)
        if n == 0:
            return np.zeros(0, dtype=bool), np.zeros(0)
        t_ref = float(np.max(t_meas))
        if t_ref > self.t:
            self._predict(t_ref - self.t)
        dt = np.asarray(t_meas, dtype=float) - self.t
        pa, pb = self.anchors[rows_a], self.anchors[rows_b]

        def model(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            at = x[:3][None, :] + dt[:, None] * x[3:][None, :]  # each pair at its own instant
            h, g = predict(at, pa, pb)
            return h, np.c_[g, g * dt[:, None]]

        h, hm = model(self.x)
        y = z - h
        s = hm @ self.p @ hm.T + r
        cfg = self.cfg
        use = self._drop_delayed_anchors(rows_a, rows_b, y, s, np.ones(n, dtype=bool))
        nu = np.abs(y) / np.sqrt(np.maximum(np.diag(s), 1e-18))
        use &= nu <= cfg.gate_sigma
        scale = np.ones(n)
        if cfg.huber_k > 0:
            big = use & (nu > cfg.huber_k)
            scale[big] = nu[big] / cfg.huber_k
        accepted = int(use.sum())
        if accepted:
            k_idx = np.flatnonzero(use)
            sq = np.sqrt(scale[k_idx])
            rk = r[np.ix_(k_idx, k_idx)] * np.outer(sq, sq)
            hk = hm[k_idx]
            sk = hk @ self.p @ hk.T + rk
            gain = np.linalg.solve(sk, hk @ self.p).T
            self.x = self.x + gain @ y[k_idx]
            ikh = np.eye(6) - gain @ hk
            self.p = ikh @ self.p @ ikh.T + gain @ rk @ gain.T
            self.last_accept_t = self.t
        self.rejecting = self.rejecting + 1 if n >= 3 and 2 * (n - accepted) > n else 0
        h_after, _ = model(self.x)
        return use, z - h_after

    def _drop_delayed_anchors(self, rows_a: np.ndarray, rows_b: np.ndarray, y: np.ndarray, s: np.ndarray,
                              use: np.ndarray) -> np.ndarray:
        """Pairs of anchors whose packets reach the tag late (NLOS) are not used.

        A blocked anchor x delays its own packets only, so every pair with x moves by the same
        delay beta >= 0, with sign +1 where x is b and -1 where x is a (incidence c_x). The
        generalized least-squares delay beta = c' S^-1 y / c' S^-1 c has std 1 / sqrt(c' S^-1 c);
        an anchor whose delay is significant drops out, its neighbours' pairs with it, then
        the test is repeated on the rest (at most two anchors per poll)."""
        limit = self.cfg.nlos_sigma
        if limit <= 0:
            return use
        for _ in range(2):
            k_idx = np.flatnonzero(use)
            if len(k_idx) < 4:
                break
            ra, rb = rows_a[k_idx], rows_b[k_idx]
            ids = np.unique(np.r_[ra, rb])
            c = (rb[:, None] == ids[None, :]).astype(float) - (ra[:, None] == ids[None, :]).astype(float)
            sinv_c = np.linalg.solve(s[np.ix_(k_idx, k_idx)], c)
            info = np.einsum("ij,ij->j", c, sinv_c)
            beta = (y[k_idx] @ sinv_c) / np.maximum(info, 1e-18)
            t = beta * np.sqrt(np.maximum(info, 0.0))
            # an anchor in one pair only cannot be told from a bad pair: the pair gate handles it
            t[np.sum(c != 0, axis=0) < 2] = 0.0
            worst = int(np.argmax(t))
            if t[worst] <= limit:
                break
            x = ids[worst]
            use = use & (rows_a != x) & (rows_b != x)
        return use
