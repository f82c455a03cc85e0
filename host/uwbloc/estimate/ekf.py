"""Tightly coupled range EKF: position, velocity (, acceleration), a common range offset and a
bias per anchor, with robust, self-checking updates.

Why not solve-then-filter: a fix needs one reading per anchor, but the tag ranges the anchors
round-robin (one every ~2.3 ms), so the readings of one poll come from instants up to ~15 ms
apart, and one poll may lack some anchors. The EKF uses every range on its own, at its own
measurement time, and gates outliers one by one against what the motion model expects.

Each poll is one update at t_ref = the newest reading. Reading i of anchor r, taken dt_i =
t_i - t_ref <= 0 earlier, is modelled through the motion model as
    d_i = | p + dt_i v (+ dt_i^2 / 2 a) - a_r | + c + b_r + e_i,
so H_i = [u_i, dt_i u_i, (dt_i^2 / 2 u_i), 1, e_r], u_i the unit vector anchor -> tag.

Real radios (docs/simulation.md): c is the part of the antenna-delay error common to every
range (the deck's own delay; a random walk), b_r what is left per anchor, in two parts: a
constant (its delay, its antenna pattern where it is seen from, an anchor off its surveyed
place; prior std `anchor_bias_std_m`) and a part that changes as the flight changes the
directions (first-order Gauss-Markov, std `anchor_bias_drift_std_m`, time constant
`anchor_bias_drift_tau_s`). Biases are observable only where the flight makes them so: on a
known take-off pad (`hold`), or as the directions to the anchors change; until then they widen
the covariance instead of moving the position, which keeps the reported uncertainty honest.
Biases and offset survive a track restart: they belong to the radios, not to the track.

Robustness (core/rekf_glue.c): readings are applied one by one, the most consistent first, each
gated against the state the ones before it produced; beyond `huber_k` sigmas a reading's
variance grows as |z| / k (an M-estimator); a reading more than `gate_sigma` longer than
predicted is NLOS, one more than `gate_short_sigma` shorter cannot be (nothing lengthens the
straight path's opposite), so short rejections measure how wrong the state is. The noise scale
is learnt from the short side of the innovations (NLOS never lands there), so a configured
range_std_m that is too small cannot make the filter overconfident.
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
        self.kin = self.dims * self.orders
        self.offset = self.cfg.estimate_offset
        self.anchors = np.asarray(anchor_positions, dtype=float)
        na = len(self.anchors)
        c = self.cfg
        self.nb = na if c.anchor_bias_std_m > 0 else 0
        # the constant block, and the drifting block (Gauss-Markov)
        self.blocks = [(0.0, c.anchor_bias_std_m ** 2)] if self.nb else []
        if self.nb and c.anchor_bias_drift_std_m > 0:
            self.blocks.append((c.anchor_bias_drift_tau_s, c.anchor_bias_drift_std_m ** 2))
        self.b0 = self.kin + (1 if self.offset else 0)  # first per-anchor bias state
        self.n = self.b0 + self.nb * len(self.blocks)
        rows = np.arange(self.b0, self.b0 + self.nb)
        self._cross_idx = rows * self.n + rows + self.nb  # P[b_i, drift_i] in P's flat storage
        if self.n > lib.REKF_MAX_STATE or na > lib.REKF_MAX_ANCHORS:
            raise ValueError(f"EKF state of {self.n} ({na} anchors) exceeds the kernel's {lib.REKF_MAX_STATE} "
                             f"({lib.REKF_MAX_ANCHORS} anchors)")
        self.x = np.zeros(self.n)
        self.p = np.eye(self.n)
        self.t = 0.0
        self.initialized = False
        self.biases_initialized = False
        self.last_accept_t = -math.inf
        self.rejecting = 0      # consecutive polls in which most readings were rejected
        self.short_streak = 0   # consecutive polls with readings far shorter than predicted
        # The arithmetic (F, Q, the gated update) is the C kernel's (core/rekf_glue.c): Q is
        # continuous white noise on the highest derivative, the offset a random walk.
        blocks = self.blocks + [(0.0, 0.0)] * (2 - len(self.blocks))
        self._model = ffi.new("struct rekf_model *", {
            "dims": self.dims, "orders": self.orders, "offset": int(self.offset), "biases": self.nb,
            "bias_blocks": len(self.blocks), "n": self.n, "anchors": na, "fixed_z": self.fixed_z,
            "accel_noise": c.accel_noise, "offset_walk": c.offset_walk,
            "bias_tau": [b[0] for b in blocks], "bias_var": [b[1] for b in blocks],
            "anchor_xyz": [float(v) for v in self.anchors.ravel()]})
        self.gate = ffi.new("struct rekf_gate *", {
            "gate_long": c.gate_sigma, "gate_short": c.gate_short_sigma, "huber_k": c.huber_k,
            "bias_gate": c.bias_gate_sigma, "bias_gate_long": c.bias_gate_long_sigma, "lam": 1.0,
            "lam_alpha": c.noise_adapt_rate if c.adapt_noise else 0.0, "lam_min": 1.0,
            "lam_max": c.max_noise_scale ** 2, "susp_alpha": c.suspect_rate, "susp_min_m": c.suspect_min_m,
            "susp_inflation": c.suspect_inflation, "susp_short_max": max(1, na // 4)})
        self.clear_suspicion()
        self._accept = ffi.new("unsigned char[]", lib.REKF_MAX_READINGS)
        self._resid = ffi.new("double[]", lib.REKF_MAX_READINGS)
        self._z = ffi.new("double[]", lib.REKF_MAX_READINGS)
        self._m = 0
        self._bind()

    def _bind(self) -> None:
        """C views of x and P; both arrays are only ever changed in place from here on."""
        self._x_c = ffi.from_buffer("double[]", self.x)
        self._p_c = ffi.from_buffer("double[]", self.p)

    def _predict(self, dt: float) -> None:
        lib.rekf_predict(self._model, self._x_c, self._p_c, dt)
        self.t += dt

    # -- lifecycle ---------------------------------------------------------------------

    def set_noise_scale(self, scale: float) -> None:
        """Restart the learnt noise at `scale` times the configured std (e.g. from a fix)."""
        self.gate.lam = scale * scale

    def suspects(self) -> list[bool]:
        """Per anchor (anchor-set order): readings currently disagree with the filter (NLOS,
        a changed bias, a moved anchor) and count little."""
        return [v != 0 for v in ffi.unpack(self.gate.suspect, len(self.anchors))]

    def suspicion_m(self) -> list[float]:
        """Per anchor: the running mean of its innovations (m)."""
        susp: list[float] = ffi.unpack(self.gate.susp, len(self.anchors))
        return susp

    @property
    def noise_scale(self) -> float:
        """The factor the configured range std is multiplied by (learnt from the data)."""
        g = self.gate
        lam = max(g.lam, g.lam_min)
        return math.sqrt(min(lam, g.lam_max) if g.lam_max > 0 else lam)

    def init(self, position: np.ndarray, cov: np.ndarray, t: float, cross: np.ndarray | None = None,
             offset: float | None = None) -> None:
        """Start a track at a fix (velocity zero with a wide prior). The offset and bias states
        keep their estimates from the last track (their priors the first time).

        cov: the fix's covariance: of the position (dims x dims), or of [position, offset]
        when the fix solved the offset itself (`offset` its value). cross: the fix's
        covariance with the states it took as known (rows as cov's; columns: the offset and
        biases, or the biases only when it solved the offset)."""
        d, k, c = self.dims, self.kin, self.cfg
        self.ensure_bias_priors()
        cov = np.asarray(cov, dtype=float)
        solved = [*range(d)] + ([k] if offset is not None and self.offset else [])
        known = [i for i in range(k, self.n) if i not in solved]
        self.x[:k] = 0.0
        self.x[:d] = np.asarray(position, dtype=float)[:d]
        if len(solved) > d:
            self.x[k] = offset
        for i in [*range(k), *solved]:  # forget the old track's correlations
            self.p[i, :] = 0.0
            self.p[:, i] = 0.0
        q = len(solved)
        # The fix's readings span a poll while the tag moves: add a few cm to its covariance.
        block = cov[:q, :q] + np.diag([0.03 ** 2] * d + [0.0] * (q - d))
        self.p[np.ix_(solved, solved)] = block
        if cross is not None and known:
            cr = np.asarray(cross, dtype=float)[:q, :len(known)]
            self.p[np.ix_(solved, known)] = cr
            self.p[np.ix_(known, solved)] = cr.T
        self.p[d:2 * d, d:2 * d] = np.eye(d) * c.init_velocity_std ** 2
        if self.orders == 3:
            self.p[2 * d:3 * d, 2 * d:3 * d] = np.eye(d) * 4.0  # 2 m/s^2 prior
        self.t = float(t)
        self.initialized = True
        self.last_accept_t = float(t)
        self.rejecting = 0
        self.short_streak = 0

    def ensure_bias_priors(self) -> None:
        """The offset and bias states at their priors, unless a track has estimated them."""
        if self.biases_initialized:
            return
        k, c = self.kin, self.cfg
        self.x[k:] = 0.0
        self.p[:] = 0.0
        if self.offset:
            self.p[k, k] = c.offset_init_std_m ** 2
        for j, (_, var) in enumerate(self.blocks):
            for i in range(self.nb):
                self.p[self.b0 + j * self.nb + i, self.b0 + j * self.nb + i] = var
        self.biases_initialized = True

    def known_states(self, solved_offset: bool) -> list[int]:
        """The offset and bias states a fix takes as known (all, or the biases when it solves
        the offset)."""
        return [i for i in range(self.kin, self.n) if not (solved_offset and self.offset and i == self.kin)]

    def reading_row(self, row: int, known: list[int]) -> np.ndarray:
        """How a reading of anchor `row` depends on the states `known` (1 on the offset and
        on its biases)."""
        mine = {self.b0 + j * self.nb + row for j in range(len(self.blocks))}
        if self.offset:
            mine.add(self.kin)
        return np.array([1.0 if i in mine else 0.0 for i in known])

    def reset(self) -> None:
        """Forget the track (the biases stay: they belong to the radios)."""
        self.initialized = False

    def forget_biases(self) -> None:
        self.initialized = self.biases_initialized = False
        self.clear_suspicion()

    def clear_suspicion(self) -> None:
        g = self.gate
        for i in range(len(self.anchors)):
            g.susp[i] = 0.0
            g.susp_thr[i] = g.susp_min_m
            g.suspect[i] = 0

    # -- measurement -------------------------------------------------------------------

    def predicted_biases(self) -> np.ndarray:
        """What the filter adds to every anchor's geometric range (anchor-set order)."""
        x, b0, nb = self.x, self.b0, self.nb
        if not self.blocks:
            return np.full(len(self.anchors), x[self.kin] if self.offset else 0.0)
        v = x[b0:b0 + nb] + x[b0 + nb:b0 + 2 * nb] if len(self.blocks) == 2 else x[b0:b0 + nb].copy()
        if self.offset:
            v += x[self.kin]
        return v

    def bias_stds(self) -> np.ndarray:
        """Std of each anchor's own bias (the blocks together), anchor-set order."""
        if not self.nb:
            return np.zeros(len(self.anchors))
        d = self.p.diagonal()
        b0, nb = self.b0, self.nb
        var = d[b0:b0 + nb].copy()
        if len(self.blocks) == 2:
            var += d[b0 + nb:b0 + 2 * nb] + 2.0 * self.p.ravel()[self._cross_idx]
        return np.sqrt(np.maximum(var, 0.0))

    def update(self, rows: list[int], d: list[float], t_meas: list[float],
               sigma2: list[float]) -> tuple[bytes, list[float]]:
        """Process one poll's usable readings (anchor rows, ranges d taken at t_meas, with
        the configured variances sigma2).

        Returns per reading: accepted (a byte, 0 or 1) and the residual (d - predicted after
        the update; linearized at the prior, exact to second order in the correction); the
        innovations over their prior std are in `last_z()`."""
        m = len(rows)
        self._m = m
        if m == 0:
            return b"", []
        if m > lib.REKF_MAX_READINGS:
            raise ValueError(f"{m} readings in one poll exceed the kernel's {lib.REKF_MAX_READINGS}")
        t_ref = max(t_meas)
        if t_ref > self.t:
            self._predict(t_ref - self.t)
        t0 = self.t
        n_acc = lib.rekf_update(self._model, self._x_c, self._p_c, rows, d, [ti - t0 for ti in t_meas],
                                sigma2, m, self.gate, self._accept, self._resid, self._z)
        if n_acc < 0:
            raise ValueError("rekf_update refused its arguments")
        g = self.gate
        if n_acc:
            self.last_accept_t = self.t
            # Most readings rejected, poll after poll: the track has locked onto something wrong.
            self.rejecting = self.rejecting + 1 if m >= 3 and 2 * (m - n_acc) > m else 0
        # Readings of trusted anchors far shorter than the state predicts, poll after poll:
        # the state is wrong.
        self.short_streak = self.short_streak + 1 if g.short_rejects * 3 >= max(g.trusted, 3) else 0
        return ffi.unpack(self._accept, m), ffi.unpack(self._resid, m)

    def last_z(self) -> list[float]:
        """The last update's innovations over their prior std, per reading."""
        z: list[float] = ffi.unpack(self._z, self._m)
        return z

    def hold(self, position: np.ndarray, std_m: float, t: float) -> None:
        """The Crazyflie sits at a known position (its take-off pad): position and zero
        velocity as measurements, so the ranges meanwhile teach the offset and biases."""
        if t > self.t:
            self._predict(t - self.t)
        d = self.dims
        for k in range(2 * d):
            ph = self.p[:, k].copy()
            target = float(position[k]) if k < d else 0.0
            s = ph[k] + (std_m ** 2 if k < d else 0.02 ** 2)
            gain = ph / s
            self.x += gain * (target - self.x[k])
            self.p -= np.outer(gain, ph)
        self.p[:] = 0.5 * (self.p + self.p.T)
        self.last_accept_t = self.t

    # -- output ------------------------------------------------------------------------

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (3,), velocity (3,) and position covariance (3, 3) at time t (no update)."""
        d = self.dims
        dt = t - self.t
        if dt > 0:
            x, p = self.x.copy(), self.p.copy()
            lib.rekf_predict(self._model, ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", p), dt)
        else:
            x, p = self.x, self.p
        cov = p[:d, :d].copy()
        if d == 3:
            return x[:3].copy(), x[3:6].copy(), cov
        cov3 = np.zeros((3, 3))
        cov3[:2, :2] = cov
        return np.array([x[0], x[1], self.fixed_z]), np.array([x[2], x[3], 0.0]), cov3

    @property
    def offset_m(self) -> float | None:
        return float(self.x[self.kin]) if self.offset else None

    def anchor_biases(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Per-anchor bias estimates and their std (anchor-set order), or None when not modelled."""
        if not self.nb:
            return None
        # each anchor's bias: the sum over the blocks, with the blocks' covariance
        w = np.zeros((self.nb, self.n))
        for j in range(len(self.blocks)):
            w[np.arange(self.nb), self.b0 + j * self.nb + np.arange(self.nb)] = 1.0
        var = np.einsum("ij,jk,ik->i", w, self.p, w)
        return w @ self.x, np.sqrt(np.maximum(var, 0.0))

    def position_std(self, t: float | None = None) -> float:
        """sqrt(trace) of the position covariance, predicted to t when that is later than
        the last update by more than a few polls (coasting makes it grow)."""
        d = self.dims
        if t is not None and t - self.t > 0.05:
            _, _, cov = self.predict(t)
            return math.sqrt(max(float(np.trace(cov)), 0.0))
        return math.sqrt(max(sum(self.p.diagonal()[:d].tolist()), 0.0))
