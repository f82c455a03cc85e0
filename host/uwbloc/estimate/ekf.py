"""Tightly coupled range EKF: position, velocity (, acceleration) (, common range offset).

Why not solve-then-filter: a fix needs one reading per anchor, but the tag ranges the anchors
round-robin (one every ~2.3 ms), so the readings of one poll come from instants up to ~15 ms
apart, and one poll may lack some anchors. The EKF uses every range on its own, at its own
measurement time, and gates outliers one by one against what the motion model expects.

Each poll is one update at t_ref = the newest reading. Reading i, taken dt_i = t_i -
t_ref <= 0 earlier, is modelled through the motion model as
    d_i = | p + dt_i v (+ dt_i^2 / 2 a) - a_i | + b + e_i,
so H_i = [u_i, dt_i u_i, (dt_i^2 / 2 u_i), (1)], u_i the unit vector anchor -> tag. This is
exact for the motion model except for the process noise between t_i and t_ref (for 2 m/s^2 of
unmodelled acceleration over 15 ms, 0.2 mm), and costs one matrix update per poll instead of
one prediction per reading.

Outliers: readings are applied one by one, the most consistent first; a reading whose
normalized innovation against the state updated so far exceeds gate_sigma is not used (NLOS
readings are biased long; the test is two-sided, a short reading is as suspect). A track in
which most readings are rejected poll after poll has diverged and is restarted from a fix.
"""
from __future__ import annotations

import math

import numpy as np

from uwbloc._core import ffi, lib

from .config import LocalizerConfig


class RangeEkf:
    def __init__(self, anchor_positions: np.ndarray, config: LocalizerConfig) -> None:
        self.cfg = config.ekf
        self.solve_z = config.solve_z
        self.fixed_z = config.fixed_z_m
        self.dims = 3 if config.solve_z else 2
        self.orders = 3 if self.cfg.model == "ca" else 2  # p, v (, a)
        self.offset = self.cfg.estimate_offset
        self.n = self.dims * self.orders + (1 if self.offset else 0)
        self.anchors = np.asarray(anchor_positions, dtype=float)
        self._anchor_rows = [tuple(float(v) for v in row) for row in self.anchors]
        self.x = np.zeros(self.n)
        self.p = np.eye(self.n)
        self.t = 0.0
        self.initialized = False
        self.last_accept_t = -math.inf
        self.rejecting = 0  # consecutive polls in which most readings were rejected
        if self.n > lib.REKF_MAX_STATE:
            raise ValueError(f"EKF state of {self.n} exceeds the kernel's {lib.REKF_MAX_STATE}")
        # The arithmetic (F, Q, the gated update) is the C kernel's (core/rekf_glue.c): Q is
        # continuous white noise on the highest derivative, the offset a random walk.
        self._model = ffi.new("struct rekf_model *", {
            "dims": self.dims, "orders": self.orders, "offset": int(self.offset), "n": self.n,
            "fixed_z": self.fixed_z, "accel_noise": self.cfg.accel_noise, "offset_walk": self.cfg.offset_walk})
        self._bind()

    # -- model -------------------------------------------------------------------------

    def _bind(self) -> None:
        """C views of x and P; both arrays are only ever changed in place from here on."""
        self._x_c = ffi.from_buffer("double[]", self.x)
        self._p_c = ffi.from_buffer("double[]", self.p)

    def _predict(self, dt: float) -> None:
        lib.rekf_predict(self._model, self._x_c, self._p_c, dt)
        self.t += dt

    # -- lifecycle ---------------------------------------------------------------------

    def init(self, position: np.ndarray, pos_cov: np.ndarray | None, t: float, offset: float = 0.0,
             offset_var: float | None = None, offset_cross: np.ndarray | None = None) -> None:
        """Start a track at a solver fix (velocity zero with a wide prior). offset_cross: the
        fix's position-offset covariance (the two are correlated when solved together)."""
        d = self.dims
        self.x[:] = 0.0
        self.x[:d] = np.asarray(position, dtype=float)[:d]
        p = np.zeros((self.n, self.n))
        # The fix's readings span a poll while the tag moves: add a few cm to its covariance.
        base = np.eye(d) * 0.03**2
        p[:d, :d] = base + (np.asarray(pos_cov)[:d, :d] if pos_cov is not None else np.eye(d) * 0.1**2)
        p[d:2 * d, d:2 * d] = np.eye(d) * self.cfg.init_velocity_std**2
        if self.orders == 3:
            p[2 * d:3 * d, 2 * d:3 * d] = np.eye(d) * 4.0  # 2 m/s^2 prior
        if self.offset:
            self.x[-1] = offset
            p[-1, -1] = offset_var if offset_var is not None else self.cfg.offset_init_std_m**2
            if offset_cross is not None and offset_var is not None:
                p[:d, -1] = p[-1, :d] = np.asarray(offset_cross, dtype=float)[:d]
        self.p[:] = p
        self.t = float(t)
        self.initialized = True
        self.last_accept_t = float(t)
        self.rejecting = 0

    def reset(self) -> None:
        self.initialized = False

    # -- measurement -------------------------------------------------------------------

    def update(self, idx: list[int], d: list[float], t_meas: list[float],
               sigma: list[float]) -> tuple[list[bool], list[float]]:
        """Process one poll's usable readings (anchor rows idx, ranges d taken at t_meas).

        Returns (accepted, residuals d - predicted after the update) per reading; residuals
        are linearized at the prior (exact to second order in the correction)."""
        m = len(idx)
        if m == 0:
            return [], []
        if m > lib.REKF_MAX_READINGS:
            raise ValueError(f"{m} readings in one poll exceed the kernel's {lib.REKF_MAX_READINGS}")
        t_ref = max(t_meas)
        if t_ref > self.t:
            self._predict(t_ref - self.t)
        t0 = self.t
        anchors = ffi.new("double[]", [c for i in idx for c in self._anchor_rows[i]])
        accept = ffi.new("unsigned char[]", m)
        resid = ffi.new("double[]", m)
        n_acc = lib.rekf_update(self._model, self._x_c, self._p_c, anchors, d, [ti - t0 for ti in t_meas],
                                [sg * sg for sg in sigma], m, self.cfg.gate_sigma**2, accept, resid)
        if n_acc < 0:
            raise ValueError("rekf_update refused its arguments")
        if n_acc:
            self.last_accept_t = self.t
            # Most readings rejected, poll after poll: the track has locked onto something wrong.
            self.rejecting = self.rejecting + 1 if m >= 3 and 2 * (m - n_acc) > m else 0
        return [bool(a) for a in accept], list(resid)

    # -- output ------------------------------------------------------------------------

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (3,), velocity (3,) and position covariance (3, 3) at time t (no update)."""
        d = self.dims
        x, p = self.x.copy(), self.p.copy()
        dt = t - self.t
        if dt > 0:
            lib.rekf_predict(self._model, ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", p), dt)
        cov = p[:d, :d]
        if d == 3:
            return x[:3], x[3:6], cov
        cov3 = np.zeros((3, 3))
        cov3[:2, :2] = cov
        return np.array([x[0], x[1], self.fixed_z]), np.array([x[2], x[3], 0.0]), cov3

    @property
    def offset_m(self) -> float | None:
        return float(self.x[-1]) if self.offset else None

    def position_std(self, t: float | None = None) -> float:
        """sqrt(trace) of the position covariance, predicted to t when that is later than
        the last update by more than a few polls (coasting makes it grow)."""
        d = self.dims
        if t is not None and t - self.t > 0.05:
            _, _, cov = self.predict(t)
            return math.sqrt(max(float(np.trace(cov)), 0.0))
        return math.sqrt(max(sum(self.p.diagonal()[:d].tolist()), 0.0))

