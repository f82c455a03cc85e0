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
import itertools
import math
from collections import deque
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
from .solver import DEGENERATE, INSUFFICIENT, MAXITER, OK, GaussNewtonSolver, SolverResult
from .types import (AGE_SATURATION_S, CORRECTED, FRESH, STALE, VALID, BatchError, PositionEstimate, RangeBatch,
                    RangeTrace)
from .zfix import z_from_anchor

INIT, DEGRADED, COASTING, UNCERTAIN = "init", "degraded", "coasting", "uncertain"
_CONSISTENCY_WEIGHT = 0.1   # per poll: the consistency checks average over ~10 polls (150 ms)
_SHORT_SHARE_LIMIT = 0.15   # readings far shorter than predicted: impossible for a right state
_FIX_AGREE_M = 0.25         # a fresh fix's readings agree with it within max(4 sigma, this)
_FIX_MAX_DROPPED = 2        # a fresh fix may leave out this many readings (as NLOS)
_SETTLE_POLLS = 10          # a new track reports 'init' this many polls (its checks need a history)
_ACQUIRE_RETRY_S = 0.1      # without a track, a fix the readings refused is tried again this much later:
                            # a robust fix costs ~8 ms, and every 15 ms poll would spend most of a core
_FIRST_FIX_S = 0.2          # the first fix takes each anchor's median over this long
_SHORT_RESTART_POLLS = 20   # this many polls in a row with too many short readings: restart
_RESTART_PATIENCE_POLLS = 20  # after this many refused replacements, a track may be replaced anywhere
_CHI2_3_9999 = 21.1         # 99.99 % of chi-square, 3 dof: a replacement fix "far" from the track
_FAR = "far"                # _robust_fix: every agreeing fix is far from the track's prediction
_TRUSTED_WITHIN_S = 0.1     # an anchor counts for ok_min_anchors if it had a trusted reading this recently
_BIAS_STD_EVERY_S = 0.05    # the learnt biases' stds are refreshed this often (they change slowly)
_PAD_AGREE_M = 0.5          # the first fix must be this close to the take-off pad to start there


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

    __slots__ = ("rows", "sigma", "offsets", "rows_l", "sigma_l", "sigma2_l", "offsets_l")

    def __init__(self, rows: np.ndarray, sigma: np.ndarray, offsets: np.ndarray) -> None:
        self.rows, self.sigma, self.offsets = rows, sigma, offsets
        self.rows_l, self.sigma_l, self.offsets_l = rows.tolist(), sigma.tolist(), offsets.tolist()
        self.sigma2_l = (sigma * sigma).tolist()


class Localizer:
    def __init__(self, config: LocalizerConfig, anchors: AnchorSet, where: str = "host") -> None:
        self.config = config
        self.anchors = anchors
        cfg = config
        for key, table in (("anchor_range_std_m", cfg.anchor_range_std_m), ("anchor_offsets_m", cfg.anchor_offsets_m),
                           ("anchor_position_std_m", cfg.anchor_position_std_m)):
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
        self._nis = 1.0          # ekf: running mean squared normalized innovation (accepted readings)
        self._short_share = 0.0  # ekf: running share of readings far shorter than predicted
        self._settling = 0       # ekf: polls a new track still reports as 'init'
        self._short_polls = 0    # ekf: polls in a row degraded by readings far too short
        self._restart_refused = 0  # ekf: replacement fixes refused in a row (far from the track)
        self._t_first: float | None = None  # ekf: the first poll (for start_hold_s)
        self._pad_refused = False  # ekf: the first fix put the Crazyflie elsewhere than start_position_m
        self._acquire_at = -math.inf  # ekf without a track: the next fix attempt is due then
        self._pad_at = None if cfg.start_position_m is None else np.asarray(cfg.start_position_m, dtype=float)
        self._trusted_at = [-math.inf] * len(anchors)  # ekf: when each anchor last had a trusted reading accepted
        self._sus = [False] * len(anchors)  # ekf: the suspects after the last update
        self._bias_std_t, self._bias_std = -math.inf, np.zeros(len(anchors))
        var = np.square([cfg.anchor_position_std_m.get(a, (0.0, 0.0, 0.0)) for a in anchors.ids])
        self._anchor_var = var if var.any() else None  # ekf: the anchors file's own error, (n, 3) m^2
        self._anchor_sig2 = np.array([cfg.std_of(a) ** 2 for a in anchors.ids])
        self._anchor_cov_t, self._anchor_cov = -math.inf, np.zeros((3, 3))
        self._bias_ref: np.ndarray | None = None  # ekf: where the bias states started learning
        self._first_buf: deque[tuple[float, int, float]] = deque()  # ekf: readings for the first fix
        self._trace: tuple[Any, ...] | None = None
        self.last_solver_result: SolverResult | None = None

    def reset(self) -> None:
        """Forget every track and filter state (e.g. after the anchors moved)."""
        self.correction.reset()
        self.distance_filter.reset()
        if self.position_filter is not None:
            self.position_filter.reset()
        if self.ekf is not None:
            self.ekf.forget_biases()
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
        offsets, rows = bm.offsets_l, bm.rows_l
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
        if self._t_first is None:
            self._t_first = t
        on_pad = self._pad() is not None and t - self._t_first < cfg.start_hold_s
        restart = not ekf.initialized
        if ekf.initialized and ekf.position_std(t) > cfg.ekf.max_position_std_m \
                and len(timely) >= self.solver.min_anchors(False):
            # Lost (e.g. after an outage): a fresh fix is safer than linearizing metres away.
            started = self._start_track(batch, bm, d, timely, mts, t_out, fresh)
            if started is not None:
                est, filtered = started
                self._trace = (t, batch.anchor_ids, raw_d, d, filtered, fresh)
                return est
        if ekf.initialized:
            if usable:
                sig2 = bm.sigma2_l
                acc, res = ekf.update([rows[j] for j in usable], [d[j] for j in usable], [mts[j] for j in usable],
                                      [sig2[j] for j in usable])
                sus = self._sus = ekf.suspects()
                trusted_at = self._trusted_at
                for j, a_, r_ in zip(usable, acc, res):
                    used[j] = a_ != 0
                    residuals[j] = r_
                    if a_ and not sus[rows[j]]:
                        trusted_at[rows[j]] = t
                self._judge_consistency(len(usable))
            pad = self._pad()
            if on_pad and pad is not None:
                ekf.hold(pad, cfg.start_position_std_m, t)
            too_short = (ekf.short_streak >= cfg.ekf.diverged_after_polls
                         or self._short_polls >= _SHORT_RESTART_POLLS)
            restart = not on_pad and (t - ekf.last_accept_t > cfg.ekf.reinit_after_s
                                      or (not usable and ekf.position_std(t) > cfg.ekf.max_position_std_m)
                                      or ekf.rejecting >= cfg.ekf.diverged_after_polls or too_short)
            if restart and too_short:
                # Ranges far shorter than predicted, poll after poll: nothing shortens a path, so
                # the learnt offset and biases are too long (NLOS taught them while their priors
                # were wide); a fix that took them as known would land wrong again.
                ekf.forget_biases()
                self._pad_refused = True  # the take-off pad is for the first track only
            # (Many anchors suspect for reading long is NLOS, not a wrong state: the track coasts on
            # the others, its poses degraded; a fresh fix then would take blocked readings in.)
        if restart:
            started = self._start_track(batch, bm, d, timely, mts, t_out, fresh)
            if started is not None:
                est, filtered = started
                self._trace = (t, batch.anchor_ids, raw_d, d, filtered, fresh)
                return est
        if not ekf.initialized:
            self._trace = (t, batch.anchor_ids, raw_d, d, [math.nan] * n, fresh)
            return None
        pos, vel, cov = ekf.predict(t_out)
        if self._anchor_var is not None:
            cov = cov + self._anchor_position_cov(pos, t)
        std = math.sqrt(max(sum(cov.diagonal().tolist()), 0.0))
        if std > cfg.ekf.max_position_std_m:
            status = UNCERTAIN
        elif not any(used):
            status = COASTING
        elif self._settling > 0:
            self._settling -= 1
            status = INIT  # a new track proves itself over a few polls before it is 'ok'
        elif (std > cfg.degraded_std_m or self._nis > cfg.degraded_nis or self._short_share > _SHORT_SHARE_LIMIT
              or sum(1 for ta in self._trusted_at if t - ta <= _TRUSTED_WITHIN_S)
              < min(cfg.ok_min_anchors, len(self.anchors))):
            status = DEGRADED
        else:
            status = OK
        extra = ekf.predicted_biases()[bm.rows] if ekf.offset or ekf.nb else None
        self._trace = (t, batch.anchor_ids, raw_d, d, self._lazy_ekf_ranges(pos, bm, extra), fresh)
        sus = self._sus
        if t - self._bias_std_t >= _BIAS_STD_EVERY_S:  # for the monitor, which looks every 0.1 s
            self._bias_std_t, self._bias_std = t, ekf.bias_stds()
        return PositionEstimate(t_out, pos, vel, cov, np.array(used), np.array(residuals), status, ekf.offset_m,
                                extra, np.array([sus[r] for r in bm.rows_l]), self._bias_std[bm.rows])

    def _anchor_position_cov(self, position: np.ndarray, t: float) -> np.ndarray:
        """What the anchors' own position errors (`anchor_position_std_m`) add to the position's
        covariance: an anchor off by e moves its range by -u.e (u the unit vector anchor -> tag).
        Each anchor's bias state has taken in that error as seen from where the track began (the
        pad), -u0.e, so what is left is -(u - u0).e, variance (u - u0)^T diag(sigma^2) (u - u0),
        which a fix of all anchors with their common offset passes on through its gain A (first
        order). Refreshed as the geometry changes (every _BIAS_STD_EVERY_S)."""
        if t - self._anchor_cov_t < _BIAS_STD_EVERY_S:
            return self._anchor_cov
        assert self._anchor_var is not None and self.ekf is not None
        if self._bias_ref is None:
            self._bias_ref = np.asarray(position, dtype=float).copy()
        dims = self.ekf.dims
        a_pos = self.anchors.positions

        def units(p: np.ndarray) -> np.ndarray:
            diff = p - a_pos
            return diff / np.maximum(np.linalg.norm(diff, axis=1), 1e-9)[:, None]  # type: ignore[no-any-return]

        unit = units(position)
        moved = unit - units(self._bias_ref)
        range_var = np.einsum("ij,ij->i", moved * moved, self._anchor_var)
        u = unit[:, :dims]
        h = np.c_[u, np.ones(len(u))] if self.ekf.offset else u
        w = 1.0 / self._anchor_sig2
        try:
            gain = np.linalg.solve(h.T @ (h * w[:, None]), h.T * w)[:dims]
        except np.linalg.LinAlgError:
            return self._anchor_cov
        cov = np.zeros((3, 3))
        cov[:dims, :dims] = (gain * range_var) @ gain.T
        self._anchor_cov_t, self._anchor_cov = t, cov
        return cov

    def _judge_consistency(self, readings: int) -> None:
        """Running averages (about 10 polls) of how the ranges agree with the state: the mean
        squared normalized innovation of the accepted ones, and the share far too short."""
        g = self.ekf.gate  # type: ignore[union-attr]
        a = _CONSISTENCY_WEIGHT
        if g.nis_n:
            self._nis += a * (g.nis / g.nis_n - self._nis)
        if g.trusted:
            self._short_share += a * (g.short_rejects / g.trusted - self._short_share)
        self._short_polls = self._short_polls + 1 if self._short_share > _SHORT_SHARE_LIMIT else 0

    def _anchor_bias(self, bm: _BatchMap) -> np.ndarray | None:
        """The estimated offset + per-anchor bias of each anchor in the batch (what the filter
        adds to its geometric range), or None when the filter models neither."""
        ekf = self.ekf
        if ekf is None or not (ekf.offset or ekf.nb):
            return None
        bias: np.ndarray = ekf.predicted_biases()[bm.rows]
        return bias

    def _lazy_ekf_ranges(self, position: np.ndarray, bm: _BatchMap,
                         extra: np.ndarray | None = None) -> Callable[[], np.ndarray]:
        """The ranges the estimate predicts (with the biases it adds), computed when asked."""
        ekf = self.ekf
        assert ekf is not None
        if extra is None:
            extra = ekf.predicted_biases()[bm.rows]
        return lambda: self._predicted_ranges(position, bm, None) + extra

    def _corrected(self, raw: np.ndarray, flags: np.ndarray, bm: _BatchMap, onboard: bool) -> np.ndarray:
        """eq. 5.2 on the host; the correction's state is kept in anchor-set order."""
        valid = ((flags & VALID) != 0) & (raw > 0.0) & np.isfinite(raw)
        full_d = np.zeros(len(self.anchors))
        full_f = np.zeros(len(self.anchors), dtype=np.int64)
        full_d[bm.rows] = np.where(valid, raw, 0.0)
        full_f[bm.rows] = np.where(valid, flags, 0)
        return np.where(valid, self.correction.apply(full_d, full_f, onboard)[bm.rows], raw)

    def _start_track(self, batch: RangeBatch, bm: _BatchMap, d: list[float], cand: list[int], mts: list[float],
                     t_out: float, fresh: list[bool]) -> tuple[PositionEstimate, Filtered] | None:
        """Fix from the latest readings; start the EKF on success. Returns (estimate,
        filtered) to report, or None to carry on with the old track (if any).

        The first fix (offset and biases unknown) waits for `_FIRST_FIX_S` of readings and
        uses each anchor's median over them (a reading in three may be NLOS); it solves the
        common offset too when there are anchors enough. Later fixes take the offset and the
        per-anchor biases the filter has learnt as known, and carry their uncertainty into the
        new track's covariance."""
        ekf = self.ekf
        assert ekf is not None
        n = len(d)
        first = not ekf.biases_initialized
        if first:
            self._buffer_first(batch.t, bm, [j for j in cand if fresh[j]], d, mts)
            if batch.t < self._acquire_at:
                return None  # the readings keep being gathered; the fix waits for its retry time
            gathered = self._gather_first(batch.t)
            if gathered is None:
                return None
            rows, values, times = gathered
            positions = None
        else:
            rows = [bm.rows_l[j] for j in cand]
            known = ekf.predicted_biases()
            values = [d[j] - known[r] for j, r in zip(cand, rows)]
            times = [mts[j] for j in cand]
            positions = cand
        if not ekf.initialized and batch.t < self._acquire_at:
            return None  # the readings keep being gathered; the fix waits for its retry time
        sig = [self.config.std_of(self.anchors.ids[r]) * ekf.noise_scale for r in rows]
        prior = None
        if ekf.initialized and ekf.position_std(batch.t) <= self.config.ekf.max_position_std_m \
                and self._restart_refused < _RESTART_PATIENCE_POLLS:
            # The track may be wrong, or only blinded by NLOS: a replacement far from where it
            # predicts needs the track to have failed for a while first.
            p_pred, _, c_pred = ekf.predict(batch.t)
            prior = (p_pred, c_pred)
        res, kept, with_offset = self._robust_fix(rows, values, sig, first, prior)
        self.last_solver_result = res
        if res.status == _FAR and prior is not None:
            self._restart_refused += 1
            return None
        residuals = np.full(n, np.nan)
        if positions is not None and kept:
            residuals[[positions[i] for i in kept]] = res.residuals_m
        if res.status != OK or res.covariance is None or not kept:
            if not ekf.initialized:
                self._acquire_at = batch.t + _ACQUIRE_RETRY_S
            if not ekf.initialized and res.status == DEGENERATE:  # say why there is no track
                return (PositionEstimate(batch.t, res.position, None, None, np.zeros(n, dtype=bool), residuals,
                                         res.status), [math.nan] * n)
            return None
        self._first_buf.clear()
        self._restart_refused = 0
        if first:
            self._bias_ref = None
        ekf.ensure_bias_priors()
        rows = [rows[i] for i in kept]
        sig = [sig[i] for i in kept]
        t0 = sum(times[i] for i in kept) / len(kept)
        pad = self._pad()
        if first and pad is not None:
            # The take-off pad, if the readings agree the Crazyflie stands on it: the track starts
            # there and the biases are learnt while it sits. A pad elsewhere would teach them wrong.
            if float(np.linalg.norm(res.position - pad)) <= _PAD_AGREE_M:
                ekf.init(pad, np.eye(ekf.dims) * self.config.start_position_std_m ** 2, t0)
            else:
                self._pad_refused = True
                pad = None
        if not first or pad is None:
            cov, cross = self._fix_covariance(res, rows, sig, with_offset)
            ekf.init(res.position, cov, t0, cross, res.offset_m if with_offset else None)
        ekf.clear_suspicion()  # judged against the old track
        self._sus = [False] * len(self.anchors)
        self._settling = _SETTLE_POLLS
        self._nis = 1.0
        self._short_share = 0.0
        self._short_polls = 0
        pos, vel, pcov = ekf.predict(t_out)
        used = np.zeros(n, dtype=bool)
        if positions is not None:
            used[[positions[i] for i in kept]] = res.weights > 0.5
        return (PositionEstimate(t_out, pos, vel, pcov, used, residuals, INIT, ekf.offset_m, self._anchor_bias(bm)),
                self._lazy_ekf_ranges(pos, bm))

    def _pad(self) -> np.ndarray | None:
        """The take-off pad's position (start_position_m), unless the readings refused it."""
        return None if self._pad_refused else self._pad_at

    def _buffer_first(self, t: float, bm: _BatchMap, cand: list[int], d: list[float], mts: list[float]) -> None:
        """Keep the last _FIRST_FIX_S of readings for the first fix."""
        buf = self._first_buf
        for j in cand:
            buf.append((mts[j], bm.rows_l[j], d[j]))
        while buf and buf[0][0] < t - _FIRST_FIX_S:
            buf.popleft()

    def _gather_first(self, t: float) -> tuple[list[int], list[float], list[float]] | None:
        """Readings for the first fix: each anchor's median range and time over the last
        _FIRST_FIX_S (its latest reading when it has fewer than three: heavy frame loss),
        once that much has been gathered (None until then)."""
        buf = self._first_buf
        if not buf or buf[-1][0] - buf[0][0] < 0.8 * _FIRST_FIX_S:
            return None
        per: dict[int, list[tuple[float, float]]] = {}
        for tm, r, v in buf:
            per.setdefault(r, []).append((tm, v))
        rows, values, times = [], [], []
        for r, items in sorted(per.items()):
            rows.append(r)
            if len(items) < 3:
                times.append(items[-1][0])
                values.append(items[-1][1])
                continue
            values.append(float(np.median([v for _, v in items])))
            times.append(float(np.median([tm for tm, _ in items])))
        return rows, values, times

    def _robust_fix(self, rows: list[int], values: list[float], sig: list[float], first: bool,
                    prior: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[SolverResult, list[int], bool]:
        """A fix the readings agree with. NLOS only ever lengthens a range, so the answer is
        the largest set of readings that agree with their fix (within max(4 sigma, 0.25 m))
        while every reading left out is longer than that fix predicts: the full set first,
        then without one, then without two (the cheapest agreeing set of a size wins).
        Returns (result, positions of the readings used, whether the offset was solved);
        status INSUFFICIENT when no set agrees (wait for the next poll). The first fix needs
        one reading more than its unknowns, to be checked; replacing a live track needs all
        readings but one. prior (position, covariance): a fix further than 4 sigma from it is
        refused (status _FAR)."""
        ekf = self.ekf
        assert ekf is not None
        m = len(rows)
        need = self.solver.min_anchors(False) + (1 if first else 0)
        if ekf.initialized:
            need = max(need, m - 1)
        start = self._last_output.position if self._last_output is not None else None
        limit = [max(4.0 * sg, _FIX_AGREE_M) for sg in sig]
        last: tuple[SolverResult, list[int], bool] | None = None
        far: tuple[SolverResult, list[int], bool] | None = None
        if m < need:  # too few to be checked: only say whether the geometry could fix it at all
            res, with_offset = self._solve_keep(rows, values, sig, first, start)
            status = DEGENERATE if res.status == DEGENERATE else INSUFFICIENT
            return dataclasses.replace(res, status=status), list(range(m)), with_offset
        for drop in range(0, min(_FIX_MAX_DROPPED, m - need) + 1):
            best: tuple[float, tuple[SolverResult, list[int], bool]] | None = None
            for left_out in itertools.combinations(range(m), drop):
                keep = [i for i in range(m) if i not in left_out]
                res, with_offset = self._solve_keep([rows[i] for i in keep], [values[i] for i in keep],
                                                    [sig[i] for i in keep], first, start)
                last = (res, keep, with_offset)
                if res.status != OK or res.covariance is None:  # a fix that did not converge proves nothing
                    continue
                if any(abs(r) > limit[i] for r, i in zip(res.residuals_m, keep)):
                    continue
                if left_out:  # every reading left out must read long against this fix
                    pred = np.linalg.norm(res.position - self.anchors.positions[[rows[i] for i in left_out]], axis=1)
                    pred = pred + (res.offset_m if with_offset else 0.0)
                    if any(values[i] - p <= limit[i] for i, p in zip(left_out, pred)):
                        continue
                cost = sum(w * (r / sig[i]) ** 2 for w, r, i in zip(res.weights, res.residuals_m, keep))
                if prior is not None:
                    gap = res.position - prior[0]
                    c = prior[1] + res.covariance[:3, :3] if res.covariance.shape[0] >= 3 else prior[1]
                    d2 = float(gap @ np.linalg.solve(c + np.eye(3) * 1e-6, gap))
                    if d2 > _CHI2_3_9999:
                        far = (res, keep, with_offset)
                        continue
                    cost += d2
                if best is None or cost < best[0]:
                    best = (cost, last)
            if best is not None:
                return best[1]
        if far is not None:
            return dataclasses.replace(far[0], status=_FAR), far[1], far[2]
        if last is None:
            return self.solver.solve([], [], [], None), [], False
        status = DEGENERATE if last[0].status == DEGENERATE else INSUFFICIENT
        return dataclasses.replace(last[0], status=status), last[1], last[2]

    def _solve_keep(self, rows: list[int], values: list[float], sig: list[float], first: bool,
                    start: np.ndarray | None) -> tuple[SolverResult, bool]:
        """One fix of a set of readings. A first fix does not know the common offset: it is
        solved (when there are readings enough) and not, from two starts each, and the answer
        with the least cost under the offset's prior wins (with the offset free, a fix can
        slide into the mirror image of the room through the anchors' planes)."""
        ekf = self.ekf
        assert ekf is not None
        start_l = None if start is None else np.asarray(start, dtype=float).tolist()
        if not first:
            return self.solver.solve(rows, values, sig, start_l, estimate_offset=False), False
        best: tuple[float, SolverResult, bool] | None = None
        prior_var = self.config.ekf.offset_init_std_m ** 2
        offsets = (True, False) if ekf.offset and len(rows) >= self.solver.min_anchors(True) + 1 else (False,)
        centre = self.anchors.positions.mean(axis=0).tolist()
        for with_offset in offsets:
            for s0 in (start_l, centre):
                res = self.solver.solve(rows, values, sig, s0, estimate_offset=with_offset)
                if res.status != OK:
                    continue
                cost = sum(w * (r / sg) ** 2 for w, r, sg in zip(res.weights, res.residuals_m, sig))
                cost += res.offset_m ** 2 / prior_var if with_offset else 0.0
                if best is None or cost < best[0]:
                    best = (cost, res, with_offset)
        if best is None:
            return self.solver.solve(rows, values, sig, start_l, estimate_offset=False), False
        return best[1], best[2]

    def _fix_covariance(self, res: SolverResult, rows: list[int], sig: list[float],
                        with_offset: bool) -> tuple[np.ndarray, np.ndarray]:
        """Covariance of a fix's unknowns theta ([p] or [p, offset]) and its covariance with
        the bias states it took as known. The fix solves r(p) (+ c) = d - M b_known, so
        theta - theta_true = A (noise - M eps) with A = (J^T W J)^-1 J^T W; eps the known
        states' errors (covariance P_k): Cov = A R A^T + A M P_k M^T A^T, cross = -A M P_k."""
        ekf = self.ekf
        assert ekf is not None
        dims = ekf.dims
        pos = np.asarray(res.position, dtype=float)
        diff = pos - self.anchors.positions[rows]
        u = diff / np.maximum(np.linalg.norm(diff, axis=1), 1e-9)[:, None]
        j = u[:, :dims]
        if with_offset:
            j = np.c_[j, np.ones(len(rows))]
        r = np.asarray(sig) ** 2
        w = np.asarray(res.weights, dtype=float) / r
        normal = j.T @ (j * w[:, None])
        try:
            a = np.linalg.solve(normal, j.T * w)
        except np.linalg.LinAlgError:
            a = np.linalg.pinv(normal) @ (j.T * w)
        cov = (a * r) @ a.T
        known = ekf.known_states(with_offset)
        if not known:
            return cov, np.zeros((len(cov), 0))
        mm = np.array([ekf.reading_row(row, known) for row in rows])
        pk = ekf.p[np.ix_(known, known)]
        am = a @ mm
        return cov + am @ pk @ am.T, -am @ pk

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

