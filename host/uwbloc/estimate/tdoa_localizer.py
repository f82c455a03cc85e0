"""The TDoA localizer: one `update(batch)` per poll of the tag's TDoA table, the same
`PositionEstimate` out as the range `Localizer` (docs/tdoa.md).

A track starts at the take-off point when one is given (a log starts with the Crazyflie on the
ground there), else at a fix from the poll's pairs alone (tdoa_solver.py); it restarts from a
fix when it is lost (position std beyond the limit), when every pair has been rejected for a
while, or when most pairs are rejected poll after poll (it locked onto something wrong).

Standalone in this phase: the range `Localizer` does not dispatch to it yet; the TDoA pipeline
(pipeline/tdoa_runner.py) calls it directly.
"""
from __future__ import annotations

import math

import numpy as np

from ..anchors import AnchorSet, check_geometry
from .solver import INSUFFICIENT, MAXITER, OK
from .tdoa import TdoaBatch, TdoaBatchError, noise_covariance
from .tdoa_config import TdoaConfig
from .tdoa_ekf import TdoaEkf
from .tdoa_solver import solve
from .types import PositionEstimate

_FIX_EXTRA_STD_M = 0.03  # a fix's pairs span a poll while the tag moves


class TdoaLocalizer:
    def __init__(self, config: TdoaConfig, anchors: AnchorSet, start: tuple[float, float, float] | None = None) -> None:
        check_geometry(anchors, solve_z=True)
        self.config = config
        self.anchors = anchors
        self.ekf = TdoaEkf(anchors.positions, config)
        self._start = None if start is None else np.asarray(start, dtype=float)
        self.last_fix_status: str | None = None

    def reset(self) -> None:
        self.ekf.reset()

    def _rows(self, ids: np.ndarray) -> np.ndarray:
        try:
            return np.array([self.anchors.index(int(a)) for a in ids], dtype=int)
        except KeyError:
            unknown = sorted({int(a) for a in ids} - set(self.anchors.ids))
            raise TdoaBatchError(f"batch names anchor {unknown[0]}, which is not in the anchors file "
                                 f"{list(self.anchors.ids)}") from None

    def update(self, batch: TdoaBatch) -> PositionEstimate | None:
        """One poll in, one estimate out (None while there is nothing to report yet)."""
        batch.check()
        cfg, ekf = self.config, self.ekf
        n = len(batch)
        z = np.asarray(batch.tdoa_m, dtype=float)
        mt = np.asarray(batch.measured_t, dtype=float)
        rows_a, rows_b = self._rows(batch.anchor_a), self._rows(batch.anchor_b)
        usable = np.flatnonzero(np.isfinite(z) & (batch.t - mt <= cfg.max_age_s))
        r_all = noise_covariance(np.asarray(batch.anchor_a), np.asarray(batch.anchor_b), np.asarray(batch.count),
                                 cfg.tdoa_std_m, cfg.arrival_share)
        used = np.zeros(n, dtype=bool)
        residuals = np.full(n, np.nan)
        if not ekf.initialized and self._start is not None:
            t0 = float(mt[usable].min()) if usable.size else batch.t
            ekf.init(self._start, np.eye(3) * cfg.start_std_m ** 2, t0)
            self._start = None  # only the first track starts there
        restart = not ekf.initialized or ekf.position_std(batch.t) > cfg.max_position_std_m
        if not restart and usable.size:
            u, res = ekf.update(rows_a[usable], rows_b[usable], z[usable], mt[usable], r_all[np.ix_(usable, usable)])
            used[usable] = u
            residuals[usable] = res
            restart = (batch.t - ekf.last_accept_t > cfg.reinit_after_s
                       or ekf.position_std(batch.t) > cfg.max_position_std_m
                       or ekf.rejecting >= cfg.diverged_after_polls)
        if restart:
            started = self._start_track(batch, rows_a, rows_b, z, mt, usable, r_all)
            if started is not None:
                return started
            if not ekf.initialized:
                return None
        pos, vel, cov = ekf.predict(batch.t)
        std = math.sqrt(max(float(np.trace(cov)), 0.0))
        status = "uncertain" if std > cfg.max_position_std_m else OK if used.any() else "coasting"
        return PositionEstimate(batch.t, pos, vel, cov, used, residuals, status)

    def _start_track(self, batch: TdoaBatch, rows_a: np.ndarray, rows_b: np.ndarray, z: np.ndarray, mt: np.ndarray,
                     usable: np.ndarray, r_all: np.ndarray) -> PositionEstimate | None:
        n = len(batch)
        k = usable
        res = solve(self.anchors, np.asarray(batch.anchor_a)[k], np.asarray(batch.anchor_b)[k], z[k],
                    r_all[np.ix_(k, k)])
        self.last_fix_status = res.status
        if res.status not in (OK, MAXITER) or res.covariance is None:
            if res.status == INSUFFICIENT or self.ekf.initialized:
                return None
            return PositionEstimate(batch.t, res.position, None, None, np.zeros(n, dtype=bool),
                                    np.full(n, np.nan), res.status)
        t0 = float(mt[k].mean())
        self.ekf.init(res.position, res.covariance + np.eye(3) * _FIX_EXTRA_STD_M ** 2, t0)
        pos, vel, cov = self.ekf.predict(batch.t)
        used = np.zeros(n, dtype=bool)
        used[k] = True
        residuals = np.full(n, np.nan)
        residuals[k] = res.residuals_m
        return PositionEstimate(batch.t, pos, vel, cov, used, residuals, "init")
