"""A constant-velocity EKF on TDoA pairs: position and velocity, one batch update per poll.

Each poll's pairs are taken at their own times t_i <= t_ref (the newest): pair i is modelled as
    z_i = |p + dt_i v - a_b| - |p + dt_i v - a_a| + e_i,   H_i = [g_i, dt_i g_i],
g_i the TDoA gradient (tdoa.py), e ~ N(0, R) with R the poll's covariance (pairs sharing an
anchor are correlated). Robustness against NLOS (a blocked anchor delays its packets at the tag,
biasing every pair it is in): each pair's innovation is normalised by its predicted std; beyond
`gate_sigma` the pair is dropped, beyond `huber_k` its variance is inflated by |nu| / k (the
Huber M-estimator as an iteratively reweighted update; Bitcraze's robust TDoA update does the
same on the Crazyflie). The update uses Joseph's form so P stays symmetric and positive.

Before the gate, pairs of anchors whose packets reach the tag late (NLOS) are not used: a
blocked anchor x delays its own packets only, so every pair with x moves by the same delay
beta >= 0, with sign +1 where x is b and -1 where x is a (incidence c_x). The generalized
least-squares delay beta = c' S^-1 y / c' S^-1 c has std 1 / sqrt(c' S^-1 c); an anchor whose
delay exceeds `nlos_sigma` of it drops out, its neighbours' pairs with it, then the test is
repeated on the rest (at most two anchors per poll). An anchor in one pair only cannot be told
from a bad pair: the gate handles it.
"""
from __future__ import annotations

import math

import numpy as np

from uwbloc._core import ffi, lib

from .tdoa_config import TdoaConfig


class TdoaEkf:
    """The filter's state and bookkeeping; the arithmetic (F, Q, the robust batch update) is
    the C kernel's (core/tekf_glue.c)."""

    def __init__(self, anchor_positions: np.ndarray, config: TdoaConfig) -> None:
        self.cfg = config
        self.anchors = np.asarray(anchor_positions, dtype=float)
        if len(self.anchors) > lib.TEKF_MAX_ANCHORS:
            raise ValueError(f"{len(self.anchors)} anchors exceed the TDoA kernel's {lib.TEKF_MAX_ANCHORS}")
        self._cfg = ffi.new("struct tekf_config *", {
            "accel_noise": config.accel_noise, "nlos_sigma": config.nlos_sigma, "gate_sigma": config.gate_sigma,
            "huber_k": config.huber_k, "anchors": len(self.anchors),
            "anchor_xyz": [float(v) for v in self.anchors.reshape(-1)]})
        self.x = np.zeros(6)
        self.p = np.eye(6)
        self._x_c = ffi.from_buffer("double[]", self.x)
        self._p_c = ffi.from_buffer("double[]", self.p)
        self._use = ffi.new("unsigned char[]", lib.TEKF_MAX_PAIRS)
        self._resid = ffi.new("double[]", lib.TEKF_MAX_PAIRS)
        self.t = 0.0
        self.initialized = False
        self.last_accept_t = -math.inf
        self.rejecting = 0

    def init(self, position: np.ndarray, pos_cov: np.ndarray, t: float) -> None:
        # in place: the kernel works on views of these arrays
        self.x[:3] = np.asarray(position, dtype=float)[:3]
        self.x[3:] = 0.0
        self.p[:] = 0.0
        self.p[:3, :3] = np.asarray(pos_cov, dtype=float)
        self.p[3:, 3:] = np.eye(3) * self.cfg.init_velocity_std ** 2
        self.t = float(t)
        self.initialized = True
        self.last_accept_t = float(t)
        self.rejecting = 0

    def reset(self) -> None:
        self.initialized = False

    def _predict(self, dt: float) -> None:
        if dt <= 0:
            return
        lib.tekf_predict(self._cfg, self._x_c, self._p_c, dt)
        self.t += dt

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and position covariance at t (no update)."""
        x, p = self.x.copy(), self.p.copy()
        dt = t - self.t
        if dt > 0:
            lib.tekf_predict(self._cfg, ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", p), dt)
        return x[:3], x[3:], p[:3, :3]

    def position_std(self, t: float | None = None) -> float:
        cov = self.predict(t)[2] if t is not None and t > self.t else self.p[:3, :3]
        return math.sqrt(max(float(np.trace(cov)), 0.0))

    def update(self, rows_a: np.ndarray, rows_b: np.ndarray, z: np.ndarray, t_meas: np.ndarray,
               r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One poll. Returns (used (N,) bool, residuals z - predicted after the update (N,))."""
        n = len(z)
        if n == 0:
            return np.zeros(0, dtype=bool), np.zeros(0)
        if n > lib.TEKF_MAX_PAIRS:
            raise ValueError(f"{n} pairs in one poll exceed the TDoA kernel's {lib.TEKF_MAX_PAIRS}")
        t_ref = float(np.max(t_meas))
        if t_ref > self.t:
            self._predict(t_ref - self.t)
        dt = np.ascontiguousarray(np.asarray(t_meas, dtype=float) - self.t)
        ra = np.ascontiguousarray(rows_a, dtype=np.intc)
        rb = np.ascontiguousarray(rows_b, dtype=np.intc)
        zc = np.ascontiguousarray(z, dtype=float)
        rc = np.ascontiguousarray(r, dtype=float)
        accepted = lib.tekf_update(self._cfg, self._x_c, self._p_c, ffi.from_buffer("int[]", ra),
                                   ffi.from_buffer("int[]", rb), ffi.from_buffer("double[]", zc),
                                   ffi.from_buffer("double[]", dt), ffi.from_buffer("double[]", rc), n,
                                   self._use, self._resid)
        if accepted < 0:
            raise ValueError("tekf_update: a covariance that is not positive definite")
        use = np.frombuffer(ffi.buffer(self._use, n), dtype=np.uint8).astype(bool)
        if accepted:
            self.last_accept_t = self.t
        self.rejecting = self.rejecting + 1 if n >= 3 and 2 * (n - accepted) > n else 0
        return use, np.frombuffer(ffi.buffer(self._resid, n * 8), dtype=float).copy()
