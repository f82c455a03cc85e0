"""The host localization pipeline: one `Localizer.update(batch)` per poll of the distance table.

Methods (LocalizerConfig.method):
  seed    eq. 5.2 -> distance KF (eq. 2.16-2.17) -> Gauss-Newton, squared form, warm start
          -> optional z from one anchor (seed 4.4) -> position KF (eq. 2.18)
  solver  robust Gauss-Newton fix from the latest readings -> optional z fix -> position filter
  ekf     tightly coupled range EKF (ekf.py), started and restarted from a solver fix (the
          default: the lowest error of the three on the synthetic flights of bench/synthetic.py,
          tests/estimate/test_est_localizer.py)

Usage:
    loc = Localizer(LocalizerConfig.from_mapping(cfg["host"]), load_anchors(path))
    est = loc.update(batch)      # PositionEstimate | None (None: nothing to say yet)
    loc.trace                    # per-anchor raw / corrected / filtered ranges of that batch
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..anchors import AnchorSet, check_geometry, flat_dimension
from ..configfile import ConfigError
from ..range_bias import RangeBiasModel
from .config import LocalizerConfig
from .correction import ThresholdCorrection
from .distance_filter import DistanceFilter
from .ekf import RangeEkf
from .position_filter import CvPositionFilter, StaticPositionFilter
from .solver import INSUFFICIENT, MAXITER, OK, GaussNewtonSolver, SolverResult
from .types import (AGE_SATURATION_S, CORRECTED, FRESH, STALE, VALID, BatchError, PositionEstimate, RangeBatch,
                    RangeTrace)
from .zfix import z_from_anchor


#: A trace's filtered ranges: values, or the function that computes them if a trace is read.
Filtered = np.ndarray | list[float] | Callable[[], np.ndarray]


def debias(model: RangeBiasModel, batch: RangeBatch, tag_position: np.ndarray | None) -> RangeBatch:
    """The batch with every reading's predicted bias subtracted, seen from `tag_position` (the
    previous estimate: the angles change little in one poll; None: constant terms only). A value
    of 0 (no reading) stays 0; one the correction would make non-positive becomes NaN (unusable)."""
    d = np.asarray(batch.distances_m, dtype=float)
    corrected = d - model.bias_m(batch.anchor_ids, tag_position)
    corrected[corrected <= 0] = np.nan
    corrected[d <= 0] = 0.0
    return RangeBatch(batch.t, batch.anchor_ids, corrected, batch.flags, batch.measured_t, batch.onboard_correction)


class _BatchMap:
    """Constants for one order of anchor ids in batches: rows, stds, calibration offsets."""

    __slots__ = ("rows", "sigma", "offsets", "rows_l", "sigma_l", "offsets_l")

    def __init__(self, rows: np.ndarray, sigma: np.ndarray, offsets: np.ndarray) -> None:
        self.rows, self.sigma, self.offsets = rows, sigma, offsets
        self.rows_l, self.sigma_l, self.offsets_l = rows.tolist(), sigma.tolist(), offsets.tolist()


class Localizer:
    def __init__(self, config: LocalizerConfig, anchors: AnchorSet, where: str = "host") -> None:
        self.config = config
        self.anchors = anchors
        cfg = config
        for key, table in (("anchor_range_std_m", cfg.anchor_range_std_m), ("anchor_offsets_m", cfg.anchor_offsets_m)):
            for a in table:
                if a not in anchors:
                    raise ConfigError(f"{where}.{key}.{a}: anchor {a} is not in the anchors file")
        zfix = cfg.zfix.enabled and cfg.method in ("seed", "solver")
        if zfix and cfg.zfix.anchor not in anchors:
            raise ConfigError(f"{where}.zfix.anchor: anchor {cfg.zfix.anchor} is not in the anchors file")
        # With z from one anchor, coplanar anchors are fine: x, y are solved at the current z.
        coplanar = flat_dimension(anchors.positions)[0] < 3
        self._xy_only = zfix and cfg.solve_z and coplanar
        check_geometry(anchors, solve_z=cfg.solve_z and not self._xy_only)
        solver_cfg = cfg.resolved_solver()
        if cfg.method == "ekf":
            solver_cfg = dataclasses.replace(solver_cfg, estimate_offset=cfg.ekf.estimate_offset)
        self.solver = GaussNewtonSolver(
            anchors, solver_cfg, solve_z=cfg.solve_z and not self._xy_only, fixed_z=cfg.fixed_z_m
        )
        n = len(anchors)
        self.correction = ThresholdCorrection(n, cfg.correction)
        self.distance_filter = DistanceFilter(n, cfg.distance_filter)
        model = cfg.position_model()
        self.position_filter: StaticPositionFilter | CvPositionFilter | None = (
            StaticPositionFilter(cfg.position_filter) if model == "static"
            else CvPositionFilter(cfg.position_filter) if model == "cv" else None
        )
        self.ekf = RangeEkf(anchors.positions, cfg) if cfg.method == "ekf" else None
        self._correct = cfg.correction_on()
        self._maps: dict[bytes | tuple[int, ...], _BatchMap] = {}
        self._last_fix: np.ndarray | None = None
        self._z = cfg.fixed_z_m if not cfg.solve_z else None  # current z for the xy-only solve
        self._last_output: PositionEstimate | None = None
        self._trace: tuple[Any, ...] | None = None
        self.last_solver_result: SolverResult | None = None

    def reset(self) -> None:
        """Forget every track and filter state (e.g. after the anchors moved)."""
        self.correction.reset()
        self.distance_filter.reset()
        if self.position_filter is not None:
            self.position_filter.reset()
        if self.ekf is not None:
            self.ekf.reset()
        self._last_fix = None
        self._last_output = None

    # -- batch plumbing ----------------------------------------------------------------

    def _map(self, ids: np.ndarray) -> _BatchMap:
        key = ids.tobytes() if isinstance(ids, np.ndarray) else tuple(ids)
        bm = self._maps.get(key)
        if bm is None:
            key_ids = tuple(int(i) for i in ids)
            rows = []
            for a in key_ids:
                if a not in self.anchors:
                    raise BatchError(f"batch names anchor {a}, which is not in the anchors file "
                                     f"{list(self.anchors.ids)}")
                rows.append(self.anchors.index(a))
            if len(set(key_ids)) != len(key_ids):
                raise BatchError(f"batch names an anchor twice: {list(key_ids)}")
            cfg = self.config
            sigma = np.array([cfg.std_of(a) for a in key_ids])
            offsets = np.array([cfg.anchor_offsets_m.get(a, 0.0) for a in key_ids])
            bm = _BatchMap(np.array(rows, dtype=np.intp), sigma, offsets)
            self._maps[key] = bm
        return bm

    def update(self, batch: RangeBatch) -> PositionEstimate | None:
        """One poll in, one estimate out (None while there is nothing to report yet)."""
        n = len(batch.anchor_ids)
        if not (len(batch.distances_m) == len(batch.flags) == len(batch.measured_t) == n):
            raise BatchError(
                f"batch arrays differ in length: {n} ids, {len(batch.distances_m)} distances, "
                f"{len(batch.flags)} flags, {len(batch.measured_t)} times"
            )
        if self.anchors.range_bias is not None:  # calibrated bias, seen from the last estimate (range_bias.py)
            last = self._last_output
            batch = debias(self.anchors.range_bias, batch, None if last is None else last.position)
        bm = self._map(batch.anchor_ids)
        if self.config.method == "ekf":
            est = self._update_ekf(batch, bm)
        else:
            est = self._update_numpy(batch, bm)
        if est is not None:
            self._last_output = est
        return est

    @property
    def trace(self) -> RangeTrace | None:
        """Per-anchor raw / corrected / filtered ranges of the last batch (built on demand)."""
        if self._trace is None:
            return None
        t, ids, raw, corrected, filtered, fresh = self._trace
        if callable(filtered):
            filtered = filtered()
        return RangeTrace(t, np.asarray(ids), np.asarray(raw, dtype=float), np.asarray(corrected, dtype=float),
                          np.asarray(filtered, dtype=float), np.asarray(fresh, dtype=bool))

    def _predicted_ranges(self, position: np.ndarray, bm: _BatchMap, offset: float | None) -> np.ndarray:
        diff = position - self.anchors.positions[bm.rows]
        ranges: np.ndarray = np.sqrt(np.einsum("ij,ij->i", diff, diff)) + (offset or 0.0)
        return ranges

    def _lazy_ranges(self, position: np.ndarray, bm: _BatchMap, offset: float | None) -> Callable[[], np.ndarray]:
        return lambda: self._predicted_ranges(position, bm, offset)

    # -- method ekf --------------------------------------------------------------------

    def _update_ekf(self, batch: RangeBatch, bm: _BatchMap) -> PositionEstimate | None:
        cfg = self.config
        ekf = self.ekf
        assert ekf is not None
        t = float(batch.t)
        raw = np.asarray(batch.distances_m, dtype=float).tolist()
        flags = np.asarray(batch.flags).tolist()
        mts = np.asarray(batch.measured_t, dtype=float).tolist()
        n = len(raw)
        if self._correct:
            corr = self._corrected(np.asarray(raw), np.asarray(flags), bm, batch.onboard_correction).tolist()
        else:
            corr = None
        max_r = cfg.monitor.max_range_m
        max_age = min(cfg.max_age_s, AGE_SATURATION_S - 1e-6)  # a saturated age says nothing
        drop_corr = CORRECTED if cfg.ekf.drop_corrected else 0
        offsets, rows, sig = bm.offsets_l, bm.rows_l, bm.sigma_l
        d = [math.nan] * n
        raw_d = [math.nan] * n  # before eq. 5.2, for the trace
        fresh = [False] * n
        usable: list[int] = []  # positions in the batch
        timely: list[int] = []  # valid and recent, fresh or held: for (re)starting a track
        for j in range(n):
            r = raw[j]
            f = flags[j]
            if not (f & VALID) or not (0.0 < r < max_r):  # also rejects NaN
                continue
            raw_d[j] = r - offsets[j]
            dj = (corr[j] if corr is not None else r) - offsets[j]
            d[j] = dj
            if t - mts[j] <= max_age:
                timely.append(j)
                if f & FRESH:
                    fresh[j] = True
                    if not f & drop_corr:
                        usable.append(j)
            elif f & FRESH:
                fresh[j] = True
        t_out = t + cfg.predict_ahead_s
        used = [False] * n
        residuals = [math.nan] * n
        restart = not ekf.initialized
        if ekf.initialized and ekf.position_std(t) > cfg.ekf.max_position_std_m \
                and len(timely) >= self.solver.min_anchors(False):
            # Lost (e.g. after an outage): a fresh fix is safer than linearizing metres away.
            started = self._start_track(batch, bm, d, timely, mts, t_out)
            if started is not None:
                est, filtered = started
                self._trace = (t, batch.anchor_ids, raw_d, d, filtered, fresh)
                return est
        if ekf.initialized:
            if usable:
                acc, res = ekf.update([rows[j] for j in usable], [d[j] for j in usable], [mts[j] for j in usable],
                                      [sig[j] for j in usable])
                for j, a_, r_ in zip(usable, acc, res):
                    used[j] = a_
                    residuals[j] = r_
            restart = (t - ekf.last_accept_t > cfg.ekf.reinit_after_s
                       or ekf.position_std(t) > cfg.ekf.max_position_std_m
                       or ekf.rejecting >= cfg.ekf.diverged_after_polls)
        if restart:
            started = self._start_track(batch, bm, d, timely, mts, t_out)
            if started is not None:
                est, filtered = started
                self._trace = (t, batch.anchor_ids, raw_d, d, filtered, fresh)
                return est
        if not ekf.initialized:
            self._trace = (t, batch.anchor_ids, raw_d, d, [math.nan] * n, fresh)
            return None
        pos, vel, cov = ekf.predict(t_out)
        std = math.sqrt(max(sum(cov.diagonal().tolist()), 0.0))
        if std > cfg.ekf.max_position_std_m:
            status = "uncertain"
        elif any(used):
            status = OK
        else:
            status = "coasting"
        self._trace = (t, batch.anchor_ids, raw_d, d, self._lazy_ranges(pos, bm, ekf.offset_m), fresh)
        return PositionEstimate(t_out, pos, vel, cov, np.array(used), np.array(residuals), status, ekf.offset_m)

    def _corrected(self, raw: np.ndarray, flags: np.ndarray, bm: _BatchMap, onboard: bool) -> np.ndarray:
        """eq. 5.2 on the host; the correction's state is kept in anchor-set order."""
        valid = ((flags & VALID) != 0) & (raw > 0.0) & np.isfinite(raw)
        full_d = np.zeros(len(self.anchors))
        full_f = np.zeros(len(self.anchors), dtype=np.int64)
        full_d[bm.rows] = np.where(valid, raw, 0.0)
        full_f[bm.rows] = np.where(valid, flags, 0)
        return np.where(valid, self.correction.apply(full_d, full_f, onboard)[bm.rows], raw)

    def _start_track(self, batch: RangeBatch, bm: _BatchMap, d: list[float], cand: list[int], mts: list[float],
                     t_out: float) -> tuple[PositionEstimate, Filtered] | None:
        """Fix from the latest readings; start the EKF on success. Returns (estimate,
        filtered) to report, or None to carry on with the old track (if any)."""
        ekf = self.ekf
        assert ekf is not None
        n = len(d)
        # Too few anchors for the offset as a 4th unknown: start without it (prior 0).
        with_offset = ekf.offset and len(cand) >= self.solver.min_anchors(True)
        res = self.solver.solve([bm.rows_l[j] for j in cand], [d[j] for j in cand], [bm.sigma_l[j] for j in cand], None,
                                estimate_offset=with_offset)
        self.last_solver_result = res
        residuals = np.full(n, np.nan)
        residuals[cand] = res.residuals_m
        if res.status not in (OK, MAXITER) or res.covariance is None:
            if ekf.initialized:
                return None
            if res.status == INSUFFICIENT:
                return None
            est = PositionEstimate(batch.t, res.position, None, None, np.zeros(n, dtype=bool), residuals, res.status)
            return est, [math.nan] * n
        dims = ekf.dims
        cov = res.covariance
        off = res.offset_m if with_offset else 0.0
        off_var = float(cov[-1, -1]) if with_offset else None
        t0 = sum(mts[j] for j in cand) / len(cand)
        ekf.init(res.position, cov[:dims, :dims], t0, off, off_var, cov[:dims, -1] if with_offset else None)
        pos, vel, pcov = ekf.predict(t_out)
        used = np.zeros(n, dtype=bool)
        used[cand] = res.weights > 0.5
        return (PositionEstimate(t_out, pos, vel, pcov, used, residuals, "init", ekf.offset_m),
                self._lazy_ranges(pos, bm, ekf.offset_m))

    # -- methods seed and solver -------------------------------------------------------

    def _update_numpy(self, batch: RangeBatch, bm: _BatchMap) -> PositionEstimate | None:
        flags = np.asarray(batch.flags, dtype=np.int64)
        raw = np.asarray(batch.distances_m, dtype=float)
        valid = ((flags & VALID) != 0) & (raw > 0.0) & np.isfinite(raw) & (raw < self.config.monitor.max_range_m)
        fresh = valid & ((flags & FRESH) != 0)
        corrected = self._corrected(raw, flags, bm, batch.onboard_correction) if self._correct else raw
        d = np.where(valid, raw - bm.offsets, np.nan)
        dc = np.where(valid, corrected - bm.offsets, np.nan)
        age = batch.t - np.asarray(batch.measured_t, dtype=float)
        est, filtered = self._update_fix(batch, bm, flags, dc, valid, fresh, age)
        self._trace = (batch.t, batch.anchor_ids, d, dc, filtered, fresh)
        return est

    def _update_fix(self, batch: RangeBatch, bm: _BatchMap, flags: np.ndarray, d: np.ndarray, valid: np.ndarray,
                    fresh: np.ndarray, age: np.ndarray) -> tuple[PositionEstimate | None, Filtered]:
        cfg = self.config
        n = len(d)
        seed = cfg.method == "seed"
        if seed:
            full_z = np.full(len(self.anchors), np.nan)
            full_fresh = np.zeros(len(self.anchors), dtype=bool)
            full_z[bm.rows] = d
            full_fresh[bm.rows] = fresh
            filtered = self.distance_filter.update(full_z, full_fresh)[bm.rows].copy()
            cand = valid & ~np.isnan(filtered) & ((flags & STALE) == 0)
            values = filtered
        else:
            filtered = None
            cand = valid & (age <= cfg.max_age_s)
            values = d
        k = np.flatnonzero(cand)
        start = self._last_fix.tolist() if (cfg.solver.warm_start and self._last_fix is not None) else None
        if self._xy_only:
            self.solver.fixed_z = self._z if self._z is not None else self._initial_z()
        res = self.solver.solve(bm.rows[k].tolist(), values[k].tolist(), bm.sigma[k].tolist(), start)
        self.last_solver_result = res
        residuals = np.full(n, np.nan)
        residuals[k] = res.residuals_m
        used = np.zeros(n, dtype=bool)
        t_fix = float(np.mean(np.asarray(batch.measured_t, dtype=float)[k])) if k.size else batch.t
        pf = self.position_filter
        t_out = batch.t if seed else batch.t + cfg.predict_ahead_s
        if res.status in (OK, MAXITER):
            fix = res.position.copy()
            used[k] = res.weights > 0.5
            if cfg.zfix.enabled:
                fix[2] = self._zfix(fix, values, bm)
                if self._xy_only:
                    self._z = float(fix[2])
            self._last_fix = fix
            out = pf.update(fix, t_fix) if pf is not None else fix
            status = res.status
        else:
            if pf is None or (pf.x is None):
                if res.status == INSUFFICIENT and self._last_fix is None:
                    return None, filtered if filtered is not None else np.full(n, np.nan)
                out = self._last_fix if self._last_fix is not None else res.position
            else:
                out = pf.x.copy()
            status = res.status
        vel = None
        cov = res.covariance[:3, :3] if res.covariance is not None and res.covariance.shape[0] >= 3 else None
        if isinstance(pf, CvPositionFilter) and pf.x is not None:
            out, vel = pf.predict(t_out)
            cov = pf.covariance_at(t_out)
        elif isinstance(pf, StaticPositionFilter) and pf.x is not None:
            cov = pf.covariance
        offset = res.offset_m if self.solver.config.estimate_offset else None
        if filtered is None:
            filtered = self._lazy_ranges(np.asarray(out, dtype=float), bm, offset)
        return PositionEstimate(t_out, np.asarray(out, dtype=float), vel, cov, used, residuals, status,
                                offset), filtered

    def _initial_z(self) -> float:
        """Start height for the xy-only solve: 1 m on the configured side of the zfix anchor."""
        assert self.config.zfix.anchor is not None  # checked in __init__
        za = float(self.anchors.position(self.config.zfix.anchor)[2])
        return za - 1.0 if self.config.zfix.side == "below" else za + 1.0

    def _zfix(self, fix: np.ndarray, values: np.ndarray, bm: _BatchMap) -> float:
        zc = self.config.zfix
        assert zc.anchor is not None  # checked in __init__
        anchor = self.anchors.position(zc.anchor)
        where = np.flatnonzero(bm.rows == self.anchors.index(zc.anchor))
        if not where.size or not np.isfinite(values[where[0]]):
            return float(fix[2])
        r = z_from_anchor((float(fix[0]), float(fix[1])), tuple(anchor), float(values[where[0]]), zc.side,
                          zc.tolerance_m, fallback=float(fix[2]))
        return r.z

