"""Range-bias calibration against truth (`uwbloc calibrate bias`, docs/calibration.md).

A session with motion capture pairs every good ranging with the true distance at its instant
(truth interpolated linearly, never across a gap of the track). Per anchor, the error
(measured - true) is fitted on the readings before the split time T by a robust, regularized
linear model in the terms of `range_bias` and checked on the readings after T:

- robust: iteratively reweighted least squares with Huber weights (c = 1.345 robust std), and
  readings beyond `reject_k` robust std of the fit excluded (NLOS: a blocked path reads long);
- regularized: the non-constant terms are standardized and ridge-penalized, and which terms and
  how much penalty are chosen by cross-validation over contiguous time blocks of the fit part
  (each block is a part of the flight's geometry the others did not see), keeping the simplest
  candidate that is not significantly worse than the best (paired difference within its standard
  error). A short session therefore keeps the constant only, unless the angles pay on data the
  fit did not see.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.range_bias import TERMS, AnchorBias, RangeBiasModel, features, geometry
from uwbloc.metrics import robust_std
from uwbloc.recording import RangeLog
from uwbloc.truth import TruthTrack

from .errors import CalibrationError

DEFAULT_SPLIT = 2.0 / 3.0  # share of the session the fit uses when no --until-s is given
# Candidate term sets, simplest first: the constant, then elevation, then azimuth, then distance.
TERM_SETS: tuple[tuple[str, ...], ...] = (
    ("const_m",),
    ("const_m", "sin_el_m"),
    ("const_m", "range_scale"),
    ("const_m", "sin_el_m", "sin2_el_m"),
    ("const_m", "sin_el_m", "cos_el_cos_az_m", "cos_el_sin_az_m"),
    ("const_m", "sin_el_m", "sin2_el_m", "cos_el_cos_az_m", "cos_el_sin_az_m"),
    TERMS,
)
_HUBER_C = 1.345
_SCALE_FLOOR_M = 0.005
_MIN_FOLD_READINGS = 5
# A simpler candidate wins when it is worse than the best by less than the standard error of
# the paired fold differences and by less than _SIMPLER_WITHIN of the best score, or by less
# than _NEGLIGIBLE of it in any case.
_SIMPLER_WITHIN = 0.03
_NEGLIGIBLE = 0.01
_MIN_SPREAD = 1e-3  # a term whose column barely varies over the session is not estimable


@dataclass(frozen=True)
class BiasOptions:
    until_s: float | None = None   # split, seconds after the session start; None: DEFAULT_SPLIT of it
    min_readings: int = 30         # good readings with truth per anchor before the split
    folds: int = 5                 # time blocks of the cross-validation
    reject_k: float = 4.0          # |residual| beyond this many robust std: excluded (NLOS)
    max_truth_gap_s: float = 0.25  # no truth across a longer gap of the track
    ridges: tuple[float, ...] = (0.0, 1e-3, 1e-2, 1e-1, 1.0)  # penalty per reading, standardized terms
    term_sets: tuple[tuple[str, ...], ...] = TERM_SETS


@dataclass(frozen=True)
class Session:
    """Every good ranging that truth covers, in time order."""

    t_s: np.ndarray          # reading time (the files' clock), s
    anchor_id: np.ndarray
    measured_m: np.ndarray
    true_m: np.ndarray
    tag: np.ndarray          # (N, 3) the true tag position
    elevation: np.ndarray    # rad, of the tag seen from the anchor
    azimuth: np.ndarray      # rad
    rangings: int            # rows of the ranges file
    failed: int              # failed rangings (0 m)
    no_truth: int            # good readings outside the truth track or in one of its gaps

    @property
    def error_m(self) -> np.ndarray:
        return self.measured_m - self.true_m

    @property
    def start_s(self) -> float:
        return float(self.t_s[0])

    @property
    def end_s(self) -> float:
        return float(self.t_s[-1])


def pair_with_truth(anchors: AnchorSet, log: RangeLog, truth: TruthTrack,
                    max_gap_s: float = BiasOptions.max_truth_gap_s) -> Session:
    good = log.distance_mm > 0
    t, ids, d = log.t_s[good], log.anchor_id[good], log.distance_mm[good] / 1000.0
    tag = truth.position_at(t, max_gap_s)
    covered = np.all(np.isfinite(tag), axis=1)
    if not covered.any():
        raise CalibrationError(
            f"no time overlap between the ranges (good readings at t = {t[0]:.2f}-{t[-1]:.2f} s) and the truth "
            f"(t = {truth.t[0]:.2f}-{truth.t[-1]:.2f} s)" if t.size else "the ranges file has no good reading")
    rows = np.array([anchors.index(int(a)) for a in ids[covered]], dtype=np.intp)
    el, az, true = geometry(anchors.positions[rows], tag[covered])
    return Session(t[covered], ids[covered], d[covered], true, tag[covered], el, az, int(log.t_s.size),
                   int((~good).sum()), int((~covered).sum()))


@dataclass(frozen=True)
class PartStats:
    """Errors of one part of the session (fit or held out) before and after the model, over
    the readings the model does not exclude."""

    readings: int
    excluded: int
    before_mean_m: float
    before_std_m: float
    after_mean_m: float
    after_std_m: float

    @property
    def excluded_share(self) -> float:
        return self.excluded / self.readings if self.readings else math.nan

    @property
    def before_rms_m(self) -> float:
        return math.hypot(self.before_mean_m, self.before_std_m)

    @property
    def after_rms_m(self) -> float:
        return math.hypot(self.after_mean_m, self.after_std_m)

    @classmethod
    def of(cls, error: np.ndarray, predicted: np.ndarray, excluded: np.ndarray) -> PartStats | None:
        if not error.size:
            return None
        keep = ~excluded
        e, r = error[keep], error[keep] - predicted[keep]
        nan = math.nan
        return cls(int(error.size), int(excluded.sum()), float(e.mean()) if e.size else nan,
                   float(e.std()) if e.size else nan, float(r.mean()) if r.size else nan,
                   float(r.std()) if r.size else nan)


@dataclass(frozen=True)
class CvScore:
    terms: tuple[str, ...]
    ridge: float
    score: float      # mean truncated squared error on the held-out blocks, in robust variances
    folds: int


@dataclass(frozen=True)
class AnchorFit:
    anchor_id: int
    bias: AnchorBias
    ridge: float
    scale_m: float               # robust std of the residuals on the fit part
    fit: PartStats
    held_out: PartStats | None
    cv: tuple[CvScore, ...]      # every candidate, the chosen one marked by `bias.terms`
    unsupported: tuple[str, ...]  # terms the session's geometry cannot estimate


@dataclass(frozen=True)
class BiasCalibration:
    session: Session
    split_s: float               # absolute time of the split
    split_default: bool
    anchors: dict[int, AnchorFit]
    model: RangeBiasModel
    predicted_m: np.ndarray      # per session reading
    excluded: np.ndarray         # per session reading: beyond reject_k robust std of the model
    fit_part: PartStats          # pooled over the anchors
    held_part: PartStats | None
    options: BiasOptions = field(default_factory=BiasOptions)

    @property
    def held(self) -> np.ndarray:
        return self.session.t_s >= self.split_s

    def anchors_with_model(self, anchors: AnchorSet) -> AnchorSet:
        return AnchorSet(anchors.ids, anchors.positions, self.model)


class _Standardized:
    """The design matrix of one anchor, non-constant columns standardized on the fit part."""

    def __init__(self, x: np.ndarray) -> None:
        self.mean = x.mean(axis=0)
        self.std = x.std(axis=0)
        self.mean[0], self.std[0] = 0.0, 1.0
        # a term the session never varies (a Crazyflie that sat still) is a column of zeros, not 0/0:
        # the ridge keeps its coefficient at nothing and the constant takes what the data tells
        self.std[self.std < 1e-9] = 1.0

    def __call__(self, x: np.ndarray, cols: list[int]) -> np.ndarray:
        return (x[:, cols] - self.mean[cols]) / self.std[cols]

    def raw(self, beta: np.ndarray, cols: list[int]) -> np.ndarray:
        """Coefficients of the raw columns from those of the standardized ones."""
        out = np.zeros(len(TERMS))
        out[cols] = beta / self.std[cols]
        out[0] = beta[0] - float(np.sum(out[cols[1:]] * self.mean[cols[1:]]))
        return out


def lower_scale(residual: np.ndarray, floor: float = _SCALE_FLOOR_M) -> float:
    """Robust std of the residuals below the fit (1.4826 x their median size): a blocked path
    only ever reads long, so these are free of NLOS even when a third of the readings are not."""
    below = -residual[residual < 0]
    return max(1.4826 * float(np.median(below)), floor) if below.size >= 3 else robust_std(residual, floor)


def _solve(z: np.ndarray, y: np.ndarray, w: np.ndarray, ridge: float) -> np.ndarray:
    """Weighted least squares with a ridge penalty on every column but the constant."""
    penalty = np.full(z.shape[1], ridge * float(w.sum()))
    penalty[0] = 0.0
    zw = z * w[:, None]
    return np.linalg.lstsq(zw.T @ z + np.diag(penalty), zw.T @ y, rcond=None)[0]


def _trimmed_start(z: np.ndarray, y: np.ndarray, ridge: float, steps: int = 10) -> np.ndarray:
    """A start that blocked readings cannot drag: refit on the third of the readings lowest
    against the fit until that third stops changing. A blocked path only ever reads long, so the
    lowest third is line-of-sight even when most of an anchor's readings are not (the start sits
    about one noise std low; the reweighting that follows recentres it)."""
    beta = np.zeros(z.shape[1])
    beta[0] = float(np.median(y))
    h = max(len(y) // 3, z.shape[1] + 1)
    keep = np.zeros(len(y), dtype=bool)
    for _ in range(steps):
        new_keep = np.zeros(len(y), dtype=bool)
        new_keep[np.argpartition(y - z @ beta, h - 1)[:h]] = True
        if np.array_equal(new_keep, keep):
            break
        keep = new_keep
        beta = _solve(z, y, keep.astype(float), ridge)
    return beta


def _robust_fit(z: np.ndarray, y: np.ndarray, ridge: float, reject_k: float, start: np.ndarray | None = None,
                scale: float | None = None, iterations: int = 30) -> tuple[np.ndarray, float]:
    """Huber IRLS with a ridge penalty, readings beyond reject_k robust std (`lower_scale`)
    without weight, from a trimmed start. Returns (beta, robust std of the residuals).
    start, scale: a first estimate and a fixed robust std (else estimated at each iteration)."""
    beta = _trimmed_start(z, y, ridge) if start is None else start.copy()
    for _ in range(iterations):
        r = y - z @ beta
        s = lower_scale(r) if scale is None else scale
        u = np.abs(r) / (_HUBER_C * s)
        w = np.where(u <= 1.0, 1.0, 1.0 / np.maximum(u, 1e-12)) * (np.abs(r) <= reject_k * s)
        new = _solve(z, y, w, ridge)
        done = float(np.max(np.abs(new - beta))) < 1e-6
        beta = new
        if done:
            break
    return beta, lower_scale(y - z @ beta)


def classify(residual: np.ndarray, scale_m: float | np.ndarray, reject_k: float = BiasOptions.reject_k) -> np.ndarray:
    """The readings a fit excludes: |residual| beyond reject_k robust std (a blocked path)."""
    return np.abs(residual) > reject_k * scale_m


def _blocks(t: np.ndarray, folds: int) -> np.ndarray:
    """Fold index of each reading: contiguous time blocks of equal duration."""
    span = max(float(t[-1] - t[0]), 1e-9)
    return np.minimum(((t - t[0]) / span * folds).astype(int), folds - 1)


def _select(x: np.ndarray, y: np.ndarray, t: np.ndarray, std: _Standardized, sets: list[tuple[str, ...]],
            opt: BiasOptions) -> tuple[tuple[str, ...], float, tuple[CvScore, ...]]:
    """Cross-validated choice of terms and ridge (see the module docstring)."""
    fold = _blocks(t, opt.folds)
    usable = [k for k in range(opt.folds) if (fold == k).sum() >= _MIN_FOLD_READINGS
              and (fold != k).sum() >= max(_MIN_FOLD_READINGS, len(TERMS) + 1)]
    cols_all = list(range(len(TERMS)))
    _, s_ref = _robust_fit(std(x, cols_all), y, opt.ridges[-1], opt.reject_k)
    candidates = [(terms, ridge) for terms in sets for ridge in (opt.ridges if len(terms) > 1 else (0.0,))]
    if len(usable) < 3:  # too short to validate anything richer than the constant
        return ("const_m",), 0.0, ()
    scores = np.zeros((len(candidates), len(usable)))
    for i, (terms, ridge) in enumerate(candidates):
        cols = [TERMS.index(n) for n in terms]
        z = std(x, cols)
        whole, s_whole = _robust_fit(z, y, ridge, opt.reject_k)  # the folds start from it: a few iterations
        for j, k in enumerate(usable):
            train, test = fold != k, fold == k
            beta, _ = _robust_fit(z[train], y[train], ridge, opt.reject_k, whole, s_whole)
            r = (y[test] - z[test] @ beta) / s_ref
            scores[i, j] = float(np.mean(np.minimum(r * r, opt.reject_k ** 2)))
    mean = scores.mean(axis=1)
    best = int(np.argmin(mean))
    order = sorted(range(len(candidates)), key=lambda i: (len(candidates[i][0]), -candidates[i][1]))
    chosen = best
    for i in order:
        diff = scores[i] - scores[best]
        se = diff.std(ddof=1) / math.sqrt(len(usable))
        if diff.mean() <= max(_NEGLIGIBLE * mean[best], min(se, _SIMPLER_WITHIN * mean[best])):
            chosen = i
            break
    cv = tuple(CvScore(terms, ridge, float(m), len(usable)) for (terms, ridge), m in zip(candidates, mean))
    return candidates[chosen][0], candidates[chosen][1], cv


def _fit_anchor(x: np.ndarray, y: np.ndarray, t: np.ndarray, el: np.ndarray, dist: np.ndarray,
                opt: BiasOptions) -> tuple[AnchorBias, float, float, tuple[CvScore, ...], tuple[str, ...]]:
    std = _Standardized(x)
    unsupported = tuple(n for k, n in enumerate(TERMS) if k > 0 and std.std[k] < _MIN_SPREAD)
    sets = [s for s in opt.term_sets if not set(s) & set(unsupported)] or [("const_m",)]
    terms, ridge, cv = _select(x, y, t, std, sets, opt)
    cols = [TERMS.index(n) for n in terms]
    beta, scale = _robust_fit(std(x, cols), y, ridge, opt.reject_k)
    coef = std.raw(beta, cols)
    inl = ~classify(y - x @ coef, scale, opt.reject_k)
    values = {n: round(float(coef[TERMS.index(n)]), 5) for n in terms}
    deg = np.degrees(el[inl])
    bias = AnchorBias(**values, elevation_deg=(math.floor(float(deg.min()) * 10) / 10,
                                               math.ceil(float(deg.max()) * 10) / 10),
                      distance_m=(math.floor(float(dist[inl].min()) * 100) / 100,
                                  math.ceil(float(dist[inl].max()) * 100) / 100))
    return bias, ridge, scale, cv, unsupported


def fit_bias(anchors: AnchorSet, session: Session, options: BiasOptions = BiasOptions()) -> BiasCalibration:
    """Fit every anchor of `anchors` on the session before the split, check it after."""
    until = options.until_s
    if until is not None and not until > 0:
        raise CalibrationError(f"--until-s must be > 0 seconds after the session start, not {until}")
    duration = session.end_s - session.start_s
    split = session.start_s + (until if until is not None else DEFAULT_SPLIT * duration)
    held = session.t_s >= split
    few = []
    for a in anchors.ids:
        n = int(np.sum((session.anchor_id == a) & ~held))
        if n < options.min_readings:
            few.append(f"anchor {a} has {n}")
    if few:
        raise CalibrationError(f"too few good readings with truth before the split at {split - session.start_s:.1f} s "
                               f"(need {options.min_readings} per anchor): {', '.join(few)}")
    rows = np.array([anchors.index(int(a)) for a in session.anchor_id], dtype=np.intp)
    x_all = features(session.tag - anchors.positions[rows])
    err = session.error_m
    fits: dict[int, tuple[AnchorBias, float, float, tuple[CvScore, ...], tuple[str, ...]]] = {}
    for a in anchors.ids:
        m = (session.anchor_id == a) & ~held
        fits[a] = _fit_anchor(x_all[m], err[m], session.t_s[m], session.elevation[m], session.true_m[m], options)
    model = RangeBiasModel.from_terms({a: f[0] for a, f in fits.items()}, dict(zip(anchors.ids, anchors.positions)))
    predicted = model.bias_m(session.anchor_id, session.tag)
    scale_of = {a: f[2] for a, f in fits.items()}
    excluded = classify(err - predicted, np.array([scale_of[int(a)] for a in session.anchor_id]), options.reject_k)
    out = {}
    for a, (bias, ridge, scale, cv, unsupported) in fits.items():
        mine = session.anchor_id == a
        fit_rows, held_rows = mine & ~held, mine & held
        part = PartStats.of(err[fit_rows], predicted[fit_rows], excluded[fit_rows])
        assert part is not None
        out[a] = AnchorFit(a, bias, ridge, scale, part,
                           PartStats.of(err[held_rows], predicted[held_rows], excluded[held_rows]), cv, unsupported)
    fit_part = PartStats.of(err[~held], predicted[~held], excluded[~held])
    assert fit_part is not None
    return BiasCalibration(session, split, until is None, out, model, predicted, excluded, fit_part,
                           PartStats.of(err[held], predicted[held], excluded[held]), options)

