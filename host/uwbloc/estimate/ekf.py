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
        n, dims = self.n, self.dims
        # Constant pieces of F(dt) = I + dt S1 + dt^2/2 S2 and of Q(dt), built once.
        self._eye = np.eye(n)
        self._s1 = np.zeros((n, n))
        self._s2 = np.zeros((n, n))
        for k in range(dims):
            self._s1[k, dims + k] = 1.0
            if self.orders == 3:
                self._s1[dims + k, 2 * dims + k] = 1.0
                self._s2[k, 2 * dims + k] = 1.0
        # Q(dt) = sum_b scale_b dt^pow_b / den_b E_b: continuous white noise on the highest
        # derivative K = orders - 1 gives, between orders i and j, q dt^(2K+1-i-j) /
        # ((K-i)! (K-j)! (2K+1-i-j)); the offset is a random walk (pow 1). Kept as flat
        # indices so that adding Q is one numpy call per prediction.
        kk = self.orders - 1
        blocks, pows, scale = [], [], []
        for i in range(self.orders):
            for j in range(self.orders):
                e = np.zeros((n, n))
                for k in range(dims):
                    e[i * dims + k, j * dims + k] = 1.0
                pw = 2 * kk + 1 - i - j
                blocks.append(e)
                pows.append(pw)
                scale.append(self.cfg.accel_noise / (math.factorial(kk - i) * math.factorial(kk - j) * pw))
        if self.offset:
            e = np.zeros((n, n))
            e[-1, -1] = 1.0
            blocks.append(e)
            pows.append(1)
            scale.append(self.cfg.offset_walk)
        # Flat indices of every block's non-zeros, for P.flat[idx] += coefficients.
        flat_idx, which = [], []
        for b, e in enumerate(blocks):
            nz = np.flatnonzero(e)
            flat_idx.extend(nz.tolist())
            which.extend([b] * len(nz))
        self._q_idx = np.array(flat_idx, dtype=np.intp)
        self._q_which = np.array(which, dtype=np.intp)
        self._q_pow = np.array(pows, dtype=float)
        self._q_scale = np.array(scale)
        self._q_pp = (scale[0], pows[0])  # position block: cov of the output prediction
        self._updates = 0

    # -- model -------------------------------------------------------------------------

    def _f(self, dt: float) -> np.ndarray:
        f = self._eye + dt * self._s1
        if self.orders == 3:
            f = f + (0.5 * dt * dt) * self._s2
        return f

    def _add_q(self, p: np.ndarray, dt: float) -> None:
        """p += Q(dt), in place (p must be C-contiguous)."""
        coeff = (self._q_scale * dt**self._q_pow)[self._q_which]
        p.flat[self._q_idx] += coeff

    def _predict(self, dt: float) -> None:
        f = self._f(dt)
        self.x = f @ self.x
        p = f @ self.p @ f.T
        self._add_q(p, dt)
        self.p = p
        self.t += dt

    # -- lifecycle ---------------------------------------------------------------------

    def init(self, position: np.ndarray, pos_cov: np.ndarray | None, t: float, offset: float = 0.0,
             offset_var: float | None = None, offset_cross: np.ndarray | None = None) -> None:
        """Start a track at a solver fix (velocity zero with a wide prior). offset_cross: the
        fix's position-offset covariance (the two are correlated when solved together)."""
        d = self.dims
        self.x = np.zeros(self.n)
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
        self.p = p
        self.t = float(t)
        self.initialized = True
        self.last_accept_t = float(t)
        self.rejecting = 0

    def reset(self) -> None:
        self.initialized = False

    # -- measurement -------------------------------------------------------------------

    def update(self, idx: list[int], d: list[float], t_meas: list[float], sigma: list[float]) -> tuple[list[bool], list[float]]:
        """Process one poll's usable readings (anchor rows idx, ranges d taken at t_meas).

        Returns (accepted, residuals d - predicted after the update) per reading; residuals
        are linearized at the prior (exact to second order in the correction). The geometry is
        plain Python: for <= 16 readings that beats a dozen numpy calls on tiny arrays.
        """
        m = len(idx)
        if m == 0:
            return [], []
        t_ref = max(t_meas)
        if t_ref > self.t:
            self._predict(t_ref - self.t)
        dims, t0 = self.dims, self.t
        xs = self.x.tolist()
        off = xs[-1] if self.offset else 0.0
        ca = self.orders == 3
        zf = self.fixed_z
        anchors = self._anchor_rows
        rows = []
        nu = []
        sqrt = math.sqrt
        for i, di, ti in zip(idx, d, t_meas):
            dt = ti - t0  # <= 0: the reading is older than the state
            ax, ay, az = anchors[i]
            px = xs[0] + dt * xs[dims]
            py = xs[1] + dt * xs[dims + 1]
            if ca:
                h2 = 0.5 * dt * dt
                px += h2 * xs[2 * dims]
                py += h2 * xs[2 * dims + 1]
            if dims == 3:
                pz = xs[2] + dt * xs[5]
                if ca:
                    pz += h2 * xs[8]
            else:
                pz = zf
            dx, dy, dz = px - ax, py - ay, pz - az
            rng = sqrt(dx * dx + dy * dy + dz * dz) or 1e-9
            ux, uy = dx / rng, dy / rng
            if dims == 3:
                uz = dz / rng
                row = [ux, uy, uz, dt * ux, dt * uy, dt * uz]
                if ca:
                    row += [h2 * ux, h2 * uy, h2 * uz]
            else:
                row = [ux, uy, dt * ux, dt * uy]
                if ca:
                    row += [h2 * ux, h2 * uy]
            if self.offset:
                row.append(1.0)
            rows.append(row)
            nu.append(di - rng - off)
        h = np.array(rows)
        nu_v = np.array(nu)
        g2 = self.cfg.gate_sigma**2
        sig2 = [sg * sg for sg in sigma]
        hp = h @ self.p
        s_mat = hp @ h.T
        prior_var = [sv + s2 for sv, s2 in zip(s_mat.diagonal().tolist(), sig2)]
        dx, p, accept = None, None, [True] * m
        if all(v * v <= g2 * pv for v, pv in zip(nu, prior_var)):
            # Fast path: all readings at once, kept only if every one still fits afterwards.
            s_mat.flat[:: m + 1] = prior_var
            try:
                kt = np.linalg.solve(s_mat, hp)  # K^T = S^-1 H P
                dx = nu_v @ kt
                post = (nu_v - h @ dx).tolist()
                if not all(r * r <= g2 * s2 for r, s2 in zip(post, sig2)):
                    dx = None
                else:
                    p = self.p - hp.T @ kt
            except np.linalg.LinAlgError:
                dx = None
        if dx is None:
            dx, p, accept = self._sequential(h, nu, prior_var, sig2, g2)
        if not any(accept):
            return accept, nu
        self.x = self.x + dx
        self._updates += 1
        if self._updates % 16 == 0:  # rounding makes P drift from symmetric; cheap to fix now and then
            p = 0.5 * (p + p.T)
        self.p = p
        self.last_accept_t = self.t
        n_rej = m - sum(accept)
        # Most readings rejected, poll after poll: the track has locked onto something wrong.
        self.rejecting = self.rejecting + 1 if m >= 3 and 2 * n_rej > m else 0
        return accept, (nu_v - h @ dx).tolist()

    def _sequential(self, h: np.ndarray, nu: list[float], prior_var: list[float], sig2: list[float],
                    g2: float) -> tuple[np.ndarray, np.ndarray, list[bool]]:
        """Readings one at a time, the most consistent first, each gated against the state the
        ones before it produced: good readings pin position and offset down, so outliers stand
        out even when several arrive in one poll (a loose offset prior would otherwise widen
        every gate enough to let two NLOS readings through as "offset + z")."""
        m = len(nu)
        order = sorted(range(m), key=lambda k: nu[k] * nu[k] / prior_var[k])
        accept = [False] * m
        dx = np.zeros(self.n)
        p = self.p.copy()
        for k in order:
            hk = h[k]
            phk = p @ hk
            sk = float(hk @ phk) + sig2[k]
            innov = nu[k] - float(hk @ dx)
            if innov * innov > g2 * sk:
                continue
            gain = phk / sk
            dx += gain * innov
            p -= np.outer(gain, phk)
            accept[k] = True
        return dx, p, accept

    # -- output ------------------------------------------------------------------------

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (3,), velocity (3,) and position covariance (3, 3) at time t (no update)."""
        d = self.dims
        dt = t - self.t
        f = self._f(dt)
        fp = f[: 2 * d]
        xp = fp @ self.x
        fpos = f[:d]
        cov = fpos @ self.p @ fpos.T
        if dt > 0:
            scale, pw = self._q_pp
            cov.flat[:: d + 1] += scale * dt**pw
        if d == 3:
            return xp[:3], xp[3:6], cov
        cov3 = np.zeros((3, 3))
        cov3[:2, :2] = cov
        return np.array([xp[0], xp[1], self.fixed_z]), np.array([xp[2], xp[3], 0.0]), cov3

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

