"""Configuration of the localizer: the `host:` section of a scenario or config file.

`LocalizerConfig.from_mapping(d, where="host")` validates a mapping (unknown keys, types,
ranges) and raises `ConfigError` naming the full key path, e.g.
``host.distance_filter.w: must be > 0``. `describe()` returns a commented YAML example of every
key with its default, generated from the dataclasses below so it cannot drift from them.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from collections.abc import Mapping
from typing import Any, Literal

from ..anchors import anchor_id_problem
from .tdoa_config import TdoaConfig


from ..configfile import ConfigError  # noqa: E402  (one error type for every settings file)


# --- field helpers: the generic ones live in uwbloc.configfile (shared with scenarios) -------
from ..configfile import between as _between  # noqa: E402
from ..configfile import ge as _ge  # noqa: E402
from ..configfile import gt as _gt  # noqa: E402
from ..configfile import opt as _opt  # noqa: E402
from ..configfile import parse_dataclass as _parse_dataclass  # noqa: E402
from ..configfile import sub as _sub  # noqa: E402
from ..configfile import to_plain as _to_plain  # noqa: E402


def _anchor_id(v: int | None) -> str | None:
    return None if v is None else anchor_id_problem(v)


# --- the sections ---------------------------------------------------------------------------


@dataclass(frozen=True)
class CorrectionConfig:
    """Seed eq. 5.2 threshold correction, on the host where the firmware did not apply it."""

    enabled: bool | Literal["auto"] = _opt(
        "auto", "true | false | auto (on for method seed; solver and ekf reject outliers statistically)"
    )
    threshold_m: float = _opt(0.15, "delta-d: a reading that moved more than this since the previous one is limited",
                              _gt(0))
    rho: float = _opt(0.3, "rho: share of the jump kept, d = d_prev + rho (d - d_prev)", _between(0, 1))


@dataclass(frozen=True)
class DistanceFilterConfig:
    """Seed eq. 2.16-2.17: one static Kalman filter per anchor distance (method seed)."""

    w: float = _opt(2.0e-3, "process noise Q = w I, m^2 per poll (how far a range may wander per poll)", _gt(0))
    v: float = _opt(2.5e-3, "measurement noise R = v I, m^2 (one ranging's variance)", _gt(0))


@dataclass(frozen=True)
class SolverConfig:
    """Gauss-Newton multilateration (seed eq. 2.2-2.8), used by every method for a fix."""

    residual: Literal["auto", "range", "squared"] = _opt(
        "auto",
        "range: d - |p - a| (maximum likelihood, better conditioned) | squared: d^2 - |p - a|^2 (seed eq. 2.2) | auto: "
        "squared for method seed, else range",
    )
    loss: Literal["auto", "linear", "huber", "cauchy"] = _opt(
        "auto", "robust loss by iteratively reweighted least squares; auto: linear for method seed, else huber"
    )
    loss_scale_m: float = _opt(0.1, "residual beyond which the robust loss down-weights a range", _gt(0))
    init: Literal["auto", "linear", "seed", "centroid"] = _opt(
        "auto",
        "start without a prior fix: linear (closed form from differences of squared ranges, else the centroid) | seed "
        "(start_m) | centroid | auto: seed for method seed, else linear",
    )
    start_m: tuple[float, float, float] = _opt((5.0, 5.0, 5.0), "start for init: seed (the seed's [5, 5, 5])")
    warm_start: bool = _opt(True, "start from the previous fix when there is one")
    estimate_offset: bool = _opt(False, "solve a common range offset as a 4th unknown (uncalibrated antenna delays)")
    max_iterations: int = _opt(20, "Gauss-Newton iterations per fix (robust losses converge linearly: allow some)",
                               _between(1, 100))
    tolerance_m: float = _opt(1.0e-4, "converged when a step moves the position less than this", _gt(0))
    max_condition: float = _opt(1.0e6, "condition number of J^T J above which the fix is 'degenerate'", _gt(1))


@dataclass(frozen=True)
class ZFixConfig:
    """Seed 4.4, fig. 4.5: z from one anchor's range and the solved x, y (methods seed, solver)."""

    enabled: bool = _opt(False, "replace the solver's z by z_a -/+ sqrt(d_a^2 - dxy^2)")
    anchor: int | None = _opt(None, "anchor id to use (required when enabled)", _anchor_id)
    side: Literal["below", "above"] = _opt("below", "the tag flies below or above that anchor")
    tolerance_m: float = _opt(
        0.1, "if d_a is shorter than the horizontal distance by up to this, z = z_a; beyond, keep the solver's z",
        _ge(0),
    )


@dataclass(frozen=True)
class PositionFilterConfig:
    """Seed eq. 2.18 position Kalman filter on the solver's output (methods seed, solver)."""

    model: Literal["auto", "none", "static", "cv"] = _opt(
        "auto",
        "none | static (seed: x_k+1 = x_k) | cv (constant velocity) | auto: static for method seed, cv for solver",
    )
    w: float = _opt(2.0e-3, "static: process noise Q' = w' I, m^2 per poll", _gt(0))
    v: float = _opt(1.0e-3, "measurement noise R' = v' I, m^2 (variance of one fix)", _gt(0))
    accel_noise: float = _opt(4.0, "cv: white-acceleration spectral density, m^2/s^3", _gt(0))


@dataclass(frozen=True)
class EkfConfig:
    """Tightly coupled range EKF: each range at its own measurement time (method ekf)."""

    model: Literal["cv", "ca"] = _opt("cv", "motion model: cv (constant velocity) | ca (constant acceleration)")
    accel_noise: float = _opt(
        4.0, "cv: white-acceleration spectral density (m^2/s^3); ca: white-jerk density (m^2/s^5)", _gt(0)
    )
    estimate_offset: bool = _opt(
        True,
        "estimate a common range offset (uncalibrated antenna delays; costs nothing measurable when there is none)",
    )
    offset_init_std_m: float = _opt(0.3, "prior std of the common offset", _gt(0))
    offset_walk: float = _opt(1.0e-4, "random walk of the offset, m^2/s", _ge(0))
    anchor_bias_std_m: float = _opt(
        0.1, "prior std of each anchor's own constant range bias (its antenna delay, its pattern where it is seen "
             "from, an anchor off its surveyed place), left after a calibrated range_bias model; 0: none",
        _between(0, 1))
    anchor_bias_drift_std_m: float = _opt(
        0.04, "std of the part of each anchor's bias that changes as the flight changes the directions; 0: none",
        _between(0, 1))
    anchor_bias_drift_tau_s: float = _opt(5.0, "time constant of that part (Gauss-Markov), s", _gt(0))
    gate_sigma: float = _opt(4.0, "reject a range this many standard deviations longer than predicted (NLOS)", _gt(0))
    gate_short_sigma: float = _opt(4.0, "reject a range this many standard deviations shorter than predicted",
                                   _gt(0))
    huber_k: float = _opt(2.5, "M-estimator: beyond this many sigmas a range's variance grows as |z| / k; 0: off",
                          _ge(0))
    bias_gate_sigma: float = _opt(
        2.0, "a range this many standard deviations off teaches no bias (a sudden change is likelier NLOS); 0: off",
        _ge(0))
    bias_gate_long_sigma: float = _opt(
        0.0, "the same for a range longer than predicted (NLOS only lengthens: a tighter gate there keeps blocked "
             "readings from teaching a bias, at a small downward pull in clean noise); 0: bias_gate_sigma", _ge(0))
    adapt_noise: bool = _opt(True, "learn the range noise from the data (never below range_std_m)")
    noise_adapt_rate: float = _opt(0.01, "weight of one reading in the learnt noise (an exponential average)",
                                   _between(0, 1, lo_open=True))
    max_noise_scale: float = _opt(
        3.0, "the learnt noise is at most this many times range_std_m (beyond, poses are 'degraded' by their NIS)",
        _ge(1))
    suspect_rate: float = _opt(0.1, "weight of one reading in an anchor's running mean innovation",
                               _between(0, 1, lo_open=True))
    suspect_min_m: float = _opt(
        0.1, "an anchor whose mean innovation exceeds this (and 4 of its std) is suspect: NLOS, a changed bias, "
             "a moved anchor", _gt(0))
    suspect_inflation: float = _opt(1000.0, "a suspect anchor's readings count this many times less", _ge(1))
    drop_corrected: bool = _opt(True, "ignore readings the firmware limited by eq. 5.2 (they carry a jump of unknown "
                                      "size)")
    init_velocity_std: float = _opt(1.0, "prior velocity std when a track starts, m/s", _gt(0))
    max_position_std_m: float = _opt(0.5, "position std beyond which the status is 'uncertain' and the track restarts",
                                     _gt(0))
    reinit_after_s: float = _opt(0.5, "restart the track from a fresh fix after this long with every range rejected",
                                 _gt(0))
    diverged_after_polls: int = _opt(8, "restart the track after this many polls in a row rejecting most readings",
                                     _ge(1))


@dataclass(frozen=True)
class MonitorConfig:
    """Status analysis (seed 4.1.2): judges each anchor's readings, names the bad one."""

    dead_after_s: float = _opt(0.5, "no successful ranging for this long: the anchor is reported dead", _gt(0))
    window_s: float = _opt(2.0, "sliding window for failure share and bias", _gt(0))
    failure_share: float = _opt(0.5, "share of failed rangings in the window that is reported",
                                _between(0, 1, lo_open=True))
    min_attempts: int = _opt(10, "attempts in the window before the failure share is judged", _ge(1))
    bias_m: float = _opt(0.2, "mean residual (measured - estimated range) that is reported", _gt(0))
    bias_hold_s: float = _opt(0.3, "ekf: how long the estimator must hold an anchor suspect before it is judged",
                              _ge(0))
    bias_step_m: float = _opt(
        0.12, "ekf: an anchor whose learnt bias moves by more than this within bias_window_s is reported", _gt(0))
    bias_window_s: float = _opt(1.5, "ekf: see bias_step_m", _gt(0))
    own_bias_m: float = _opt(
        0.35, "ekf: an anchor whose learnt bias (beyond the common offset) exceeds this is reported", _gt(0))
    min_residuals: int = _opt(20, "residuals in the window before the bias is judged", _ge(1))
    max_range_m: float = _opt(30.0, "a reading beyond this is implausible", _gt(0))


@dataclass(frozen=True)
class LocalizerConfig:
    """Host-side localization: `method` chooses the pipeline, the sections configure its stages.

    seed   = eq. 5.2 correction -> distance KF -> Gauss-Newton (squared form, warm start)
             -> optional z from one anchor -> position KF (eq. 2.18), as in the seed report.
    solver = one robust Gauss-Newton fix per poll -> optional z fix -> position filter.
    ekf    = range EKF with a motion model, started from a solver fix (the default).
    """

    method: Literal["ekf", "solver", "seed"] = _opt("ekf", "ekf | solver | seed")
    solve_z: bool = _opt(True, "solve z; false: fix x, y only at height fixed_z_m")
    fixed_z_m: float = _opt(1.0, "height used when solve_z is false")
    max_age_s: float = _opt(0.1, "readings older than this when the reply arrives are not used (solver, ekf)", _gt(0))
    predict_ahead_s: float = _opt(
        0.0, "report the pose this long after the reply arrived: latency compensation (solver with cv, ekf)", _ge(0)
    )
    range_std_m: float = _opt(0.05, "std of one ranging: solver weights, EKF noise, gates", _gt(0))
    degraded_std_m: float = _opt(
        0.15, "a pose whose position std (sqrt of the covariance's trace) exceeds this is 'degraded', not 'ok'", _gt(0))
    degraded_nis: float = _opt(
        3.0, "a pose whose recent ranges disagree with it is 'degraded': the mean squared normalized innovation of "
             "the ranges shorter than predicted (NLOS cannot reach them; 1 when consistent) above this", _gt(1))
    ok_min_anchors: int = _opt(
        5, "a pose is 'ok' only with this many anchors trusted and used in the last 0.1 s: one more than a 3D fix "
           "with its offset needs, so that a wrong one shows (fewer anchors in the room: all of them)", _ge(1))
    start_position_m: tuple[float, float, float] | None = _opt(
        None, "where the Crazyflie sits when the host starts (a marked take-off pad), [x, y, z] in the anchors' frame; "
              "the ekf starts there, if its first fix agrees within 0.5 m, and learns the anchors' range biases while "
              "it sits (method ekf)")
    start_hold_s: float = _opt(0.0, "how long it sits there after the first poll (s)", _ge(0))
    start_position_std_m: float = _opt(0.03, "how well the pad's position is known (m)", _gt(0))
    anchor_range_std_m: dict[int, float] = _opt({}, "per-anchor std overriding range_std_m, {id: metres}")
    anchor_offsets_m: dict[int, float] = _opt({}, "calibrated per-anchor range offsets {id: metres}, subtracted from "
                                                  "readings")
    anchor_position_std_m: dict[int, tuple[float, float, float]] = _opt(
        {}, "how well each anchor's position is known, {id: [x, y, z] std in metres} (e.g. the self-localization's): "
            "added to every pose's covariance through the geometry (method ekf), so the reported uncertainty and "
            "the 'ok' status count the anchors file's own error")
    correction: CorrectionConfig = _sub(CorrectionConfig, "eq. 5.2 threshold correction")
    distance_filter: DistanceFilterConfig = _sub(DistanceFilterConfig, "eq. 2.16-2.17 distance filter (seed)")
    solver: SolverConfig = _sub(SolverConfig, "Gauss-Newton solver")
    zfix: ZFixConfig = _sub(ZFixConfig, "z from one anchor (seed, solver)")
    position_filter: PositionFilterConfig = _sub(PositionFilterConfig, "position filter (seed, solver)")
    ekf: EkfConfig = _sub(EkfConfig, "range EKF (ekf)")
    monitor: MonitorConfig = _sub(MonitorConfig, "anchor status analysis")
    tdoa: TdoaConfig = _sub(TdoaConfig, "TDoA localizer (replay --tdoa)")

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any] | None, where: str = "host") -> LocalizerConfig:
        cfg: LocalizerConfig = _parse_dataclass(cls, {} if d is None else d, where)
        cfg._cross_check(where)
        return cfg

    def to_mapping(self) -> dict[str, Any]:
        """Plain mapping that `from_mapping` accepts (round trip)."""
        plain: dict[str, Any] = _to_plain(self)
        return plain

    def correction_on(self) -> bool:
        """Whether the host applies eq. 5.2 (where the firmware did not)."""
        if self.correction.enabled == "auto":
            return self.method == "seed"
        return bool(self.correction.enabled)

    def resolved_solver(self) -> SolverConfig:
        """The solver section with every "auto" replaced by the method's choice."""
        seed = self.method == "seed"
        s = self.solver
        return dataclasses.replace(
            s,
            residual=("squared" if seed else "range") if s.residual == "auto" else s.residual,
            loss=("linear" if seed else "huber") if s.loss == "auto" else s.loss,
            init=("seed" if seed else "linear") if s.init == "auto" else s.init,
        )

    def position_model(self) -> str:
        m = self.position_filter.model
        return ("static" if self.method == "seed" else "cv") if m == "auto" else m

    def std_of(self, anchor_id: int) -> float:
        return self.anchor_range_std_m.get(anchor_id, self.range_std_m)

    def _cross_check(self, where: str) -> None:
        if self.zfix.enabled and self.zfix.anchor is None:
            raise ConfigError(f"{where}.zfix.anchor: required when zfix.enabled is true")
        tables: tuple[tuple[str, dict[int, Any]], ...] = (
            ("anchor_range_std_m", self.anchor_range_std_m), ("anchor_offsets_m", self.anchor_offsets_m),
            ("anchor_position_std_m", self.anchor_position_std_m))
        for key, table in tables:
            for a, v in table.items():
                problem = anchor_id_problem(a)
                if problem is not None:
                    raise ConfigError(f"{where}.{key}.{a}: {problem}")
                if key == "anchor_range_std_m" and not v > 0:
                    raise ConfigError(f"{where}.{key}.{a}: must be > 0")
                if key == "anchor_position_std_m" and not all(0 <= c <= 5.0 for c in v):
                    raise ConfigError(f"{where}.{key}.{a}: {list(v)}: each std must be between 0 and 5 m")
                if key == "anchor_offsets_m" and abs(v) > 5.0:
                    raise ConfigError(f"{where}.{key}.{a}: {v:g} m is not a plausible range offset (|offset| <= 5 m)")


# --- documentation --------------------------------------------------------------------------


def _yaml_scalar(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        text = f"{v:g}"
        mantissa, _, exp = text.partition("e")
        if "." not in mantissa and "inf" not in mantissa and "nan" not in mantissa:
            mantissa += ".0"  # YAML 1.1 needs the dot to read 1.0e-3 as a float
        return mantissa + ("e" + exp if exp else "")
    if isinstance(v, tuple):
        return "[" + ", ".join(_yaml_scalar(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_yaml_scalar(x)}" for k, x in v.items()) + "}"
    return str(v)


def describe(*classes: type, root: str = "host") -> str:
    """Commented YAML of every key of the settings classes (default: LocalizerConfig) with its
    default, as one `root:` section; parses back with `from_mapping`."""
    lines = [f"{root}:"]

    def walk(c: type, indent: str, obj: Any, top: bool) -> None:
        doc = (c.__doc__ or "").strip().splitlines()
        if doc and not top:
            lines.append(f"{indent}# {doc[0]}")
        rows = []
        for f in dataclasses.fields(c):
            if f.init and not dataclasses.is_dataclass(getattr(obj, f.name)):
                rows.append((f"{indent}{f.name}: {_yaml_scalar(getattr(obj, f.name))}", f.metadata["doc"]))
        column = max((len(text) for text, _ in rows), default=0) + 2
        lines.extend(f"{text.ljust(column)}# {doc_}" for text, doc_ in rows)
        for f in dataclasses.fields(c):
            val = getattr(obj, f.name)
            if f.init and dataclasses.is_dataclass(val):
                lines.append(f"{indent}{f.name}:")
                walk(type(val), indent + "  ", val, False)

    for cls in classes or (LocalizerConfig,):
        walk(cls, "  ", cls(), True)
    return "\n".join(lines) + "\n"
