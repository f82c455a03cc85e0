"""The numbers a run is judged by, as a JSON-ready dict and as a table for the terminal.

Keys (docs/metrics.md): rmse_m {x, y, z, 3d}, p95_m, max_m, mean_error_m, crlb_rmse_m
{x, y, z, 3d} (the per-fix Cramer-Rao bound along the same path with the same anchors and
range noise), update_rate_hz, latency_ms {p50, p99}, processing_ms {p50, p99}, poll {...},
anchors {id: {success_rate, bad_readings, corrected, ...}}, and sim_speed_x for simulations.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.estimate.crlb import CrlbResult, crlb_rmse
from uwbloc.estimate.ekf import RangeEkf
from uwbloc.estimate.status import StatusEvent
from uwbloc.metrics import ErrorStats
from uwbloc.pipeline.stats import PipelineStats


#: A range noise: metres, or a function of the anchors' distances giving each range's std.
Sigma = float | Callable[[np.ndarray], np.ndarray]


class _ErrorSums:
    """Exact running sums of the error vectors: count, RMSE, mean and max without keeping them."""

    def __init__(self) -> None:
        self.n = 0
        self.s = np.zeros(3)
        self.ss = np.zeros(3)
        self.max3 = 0.0
        self.ok_n = 0           # poses labelled ok, and of those how many lie beyond OK_LIMIT_M
        self.ok_over = 0
        self.ok_max = 0.0

    def add(self, err: np.ndarray, ok: bool) -> None:
        self.n += 1
        self.s += err
        self.ss += err * err
        e3 = float(np.sqrt(err @ err))
        self.max3 = max(self.max3, e3)
        if ok:
            self.ok_n += 1
            self.ok_over += e3 > OK_LIMIT_M
            self.ok_max = max(self.ok_max, e3)

    def merged(self, other: _ErrorSums) -> _ErrorSums:
        out = _ErrorSums()
        out.n, out.s, out.ss, out.max3 = self.n + other.n, self.s + other.s, self.ss + other.ss, \
            max(self.max3, other.max3)
        out.ok_n, out.ok_over, out.ok_max = self.ok_n + other.ok_n, self.ok_over + other.ok_over, \
            max(self.ok_max, other.ok_max)
        return out


@dataclass
class RunRecord:
    """What a run collects as it goes, to be scored at the end.

    capacity None keeps every pose (replays, tuning: finite inputs). A capacity keeps at most that
    many, evenly spread over the run (bounded.Decimated's rule), so a daemon runs in constant
    memory; count, RMSE, mean and max error stay exact (running sums), the p95 and the bound's
    path come from the kept poses."""
    t: list[float] = field(default_factory=list)
    est: list[np.ndarray] = field(default_factory=list)
    truth: list[tuple[float, float, float]] = field(default_factory=list)
    status: list[str] = field(default_factory=list)
    cov: list[np.ndarray | None] = field(default_factory=list)
    capacity: int | None = None
    status_counts: dict[str, int] = field(default_factory=dict)
    seen: int = 0
    _stride: int = 1
    _t0: float | None = None
    _warm: _ErrorSums = field(default_factory=_ErrorSums)   # poses of the first WARMUP_S
    _settled: _ErrorSums = field(default_factory=_ErrorSums)

    def add(self, t: float, position: np.ndarray, status: str, truth: tuple[float, float, float] | None,
            covariance: np.ndarray | None = None) -> None:
        k = self.seen
        self.seen += 1
        self.status_counts[status] = self.status_counts.get(status, 0) + 1
        if self._t0 is None:
            self._t0 = t
        if truth is not None:
            err = np.asarray(position, dtype=float) - np.asarray(truth, dtype=float)
            (self._warm if t < self._t0 + WARMUP_S else self._settled).add(err, status == "ok")
        if k % self._stride:
            return
        self.t.append(t)
        self.est.append(np.asarray(position, dtype=float))
        self.status.append(status)
        self.cov.append(covariance)
        if truth is not None:
            self.truth.append(truth)
        if self.capacity is not None and len(self.t) >= self.capacity:
            for column in (self.t, self.est, self.status, self.truth, self.cov):
                del column[1::2]
            self._stride *= 2

    def error_sums(self, skip_warmup: bool) -> _ErrorSums:
        return self._settled if skip_warmup else self._warm.merged(self._settled)


#: The filter's convergence after the first pose, left out of the score of runs long enough.
WARMUP_S = 1.0


def accuracy(rec: RunRecord, anchors: AnchorSet, sigma: Sigma, warmup_s: float = WARMUP_S,
             bound_of: Callable[[np.ndarray], CrlbResult] | None = None) -> dict[str, Any]:
    """Error against truth and the bound, skipping the filter's first `warmup_s` (convergence).
    bound_of(path) gives the bound along the true path (default: the range bound for `sigma`)."""
    if not rec.truth:
        return {}
    t = np.asarray(rec.t)
    skip = bool(len(t) and t[-1] - t[0] > 2 * warmup_s)
    keep = t >= t[0] + warmup_s if skip else np.ones(len(t), bool)
    est, tru = np.asarray(rec.est)[keep], np.asarray(rec.truth)[keep]
    stats = ErrorStats.from_arrays(est, tru)
    if rec.seen > len(rec.t):  # poses were dropped to bound memory: the exact sums for what they give
        sums = rec.error_sums(skip)
        n = sums.n
        axis = np.sqrt(sums.ss / n)
        stats = dataclasses.replace(stats, count=n, rmse_x=float(axis[0]), rmse_y=float(axis[1]),
                                    rmse_z=float(axis[2]), rmse_3d=float(np.sqrt(sums.ss.sum() / n)),
                                    max_3d=sums.max3,
                                    mean_error=(float(sums.s[0] / n), float(sums.s[1] / n), float(sums.s[2] / n)))
    out: dict[str, Any] = stats.to_dict()
    out["rmse_xy_per_axis_m"] = stats.rmse_xy_per_axis
    path = tru[:: max(1, len(tru) // 2000)]
    bound = bound_of(path) if bound_of is not None else crlb_rmse(anchors, path, sigma)
    out["crlb_rmse_m"] = bound.to_dict()["rmse_m"]
    out["crlb"] = bound.to_dict()
    out["scored_from_s"] = float(t[keep][0] - t[0]) if keep.any() else 0.0
    out.update(consistency(rec, keep, est - tru))
    if rec.seen > len(rec.t):  # the ok poses' exact counts, not the kept sample's
        sums = rec.error_sums(skip)
        out["ok"].update(poses=sums.ok_n, over_limit=sums.ok_over, max_m=sums.ok_max if sums.ok_n else None)
    return out


CHI2_3DOF_95 = 7.814728  # 95 % quantile of chi-square with 3 degrees of freedom
OK_LIMIT_M = 0.5         # an 'ok' pose further than this from the truth is a lie


def consistency(rec: RunRecord, keep: np.ndarray, err: np.ndarray) -> dict[str, Any]:
    """The reported uncertainty against the actual error: coverage_95 is the share of poses
    whose true position lies inside their 95 % ellipsoid (e^T C^-1 e <= chi2_3(0.95));
    nees the mean of e^T C^-1 e / 3 (1 when the covariance is right). And the 'ok' poses:
    how many, the worst, how many further than OK_LIMIT_M from the truth."""
    status = np.asarray(rec.status)[keep]
    covs = [c for c, k in zip(rec.cov, keep) if k] if len(rec.cov) == len(keep) else []
    out: dict[str, Any] = {}
    d2 = np.full(len(err), np.nan)
    for i, c in enumerate(covs):
        if c is None:
            continue
        c = np.asarray(c, dtype=float)
        try:
            d2[i] = float(err[i] @ np.linalg.solve(c, err[i]))
        except np.linalg.LinAlgError:
            continue
    has = np.isfinite(d2)
    out["coverage_95"] = float(np.mean(d2[has] <= CHI2_3DOF_95)) if has.any() else None
    out["nees"] = float(np.mean(d2[has]) / 3.0) if has.any() else None
    ok = status == "ok"
    e3 = np.linalg.norm(err, axis=1)
    ok_cov = float(np.mean(d2[ok & has] <= CHI2_3DOF_95)) if (ok & has).any() else None
    out["ok"] = {"poses": int(ok.sum()), "coverage_95": ok_cov,
                 "max_m": float(e3[ok].max()) if ok.any() else None,
                 "over_limit": int(np.sum(e3[ok] > OK_LIMIT_M)), "limit_m": OK_LIMIT_M}
    return out


class ScoredPipeline(Protocol):
    """What a run is scored by: HostPipeline's (or TdoaPipeline's) stats and events."""

    @property
    def stats(self) -> PipelineStats: ...

    @property
    def events(self) -> tuple[StatusEvent, ...]: ...


def pipeline_metrics(pipeline: ScoredPipeline, record: RunRecord, anchors: AnchorSet, sigma: Sigma,
                     bound_of: Callable[[np.ndarray], CrlbResult] | None = None) -> dict[str, Any]:
    """Everything a run of a HostPipeline is scored by; accuracy only where truth was paired.
    `anchors` are the true positions (for the bound), `sigma` the range noise (metres, or a
    function of the distance)."""
    st = pipeline.stats
    m: dict[str, Any] = {"poses": st.poses, "ok_poses": st.ok_poses}
    if record.truth:
        m.update(accuracy(record, anchors, sigma, bound_of=bound_of))
    m["update_rate_hz"] = st.update_rate_hz
    m["latency_ms"] = {"p50": _ms(st.latency.p50_s), "p99": _ms(st.latency.p99_s)}
    m["processing_ms"] = {"p50": _ms(st.processing.p50_s), "p99": _ms(st.processing.p99_s)}
    p = st.polls
    m["poll"] = {"rate_hz": p.rate_hz, "jitter_ms": p.jitter_ms, "skipped": p.skipped,
                 "timeouts": p.timeouts, "bad_replies": p.bad_replies,
                 "restored_connections": st.restored_connections}
    m["events"] = [{"t_s": e.t, "anchor": e.anchor_id, "kind": e.kind, "message": e.message}
                   for e in pipeline.events]
    m["status"] = {s: record.status_counts[s] for s in sorted(record.status_counts)}
    learnt = learnt_biases(pipeline)
    if learnt:
        m["anchors"] = learnt
    return m


def learnt_biases(pipeline: object) -> dict[str, Any]:
    """The range bias the host takes off each anchor's raw readings at the end of the run (a
    calibrated anchor_offsets_m, plus what the estimator has learnt: the common offset and the
    anchor's own), with the learnt part's std: never applied silently, always shown. (A
    calibrated range_bias model from the anchors file comes off before all of these.)"""
    localizer = getattr(pipeline, "localizer", None)
    ekf = getattr(localizer, "ekf", None)
    if localizer is None or not isinstance(ekf, RangeEkf) or not ekf.biases_initialized:
        return {}  # no range EKF (another method, or TDoA), or no track yet
    own = ekf.anchor_biases()
    offset = ekf.offset_m or 0.0
    offset_std = float(np.sqrt(ekf.p[ekf.kin, ekf.kin])) if ekf.offset else 0.0
    suspects = ekf.suspects()
    calibrated = localizer.config.anchor_offsets_m
    out = {}
    for i, a in enumerate(localizer.anchors.ids):
        b, sd = (own[0][i], own[1][i]) if own is not None else (0.0, 0.0)
        out[str(a)] = {"learnt_bias_m": float(calibrated.get(a, 0.0) + offset + b),
                       "learnt_bias_std_m": float(np.hypot(sd, offset_std)), "suspect": bool(suspects[i])}
    return out


def slot_metrics(slot_count: int, slot: int) -> dict[str, Any]:
    """The TWR time slot the deck ranged in (docs/multi-tag.md): `slots` in the metrics."""
    return {"slot_count": slot_count, "slot": slot if slot_count else None}


def _ms(x: float | None) -> float | None:
    return None if x is None else x * 1e3


def _mm(x: float) -> str:
    return f"{x * 1000:.1f}"


def _cm(x: float | None) -> str:
    return "-" if x is None else f"{x * 100:.1f}"


def table(m: dict[str, Any], title: str) -> str:
    """A plain-text summary for the terminal."""
    lines = [title]
    if "rmse_m" in m:
        r, b = m["rmse_m"], m["crlb_rmse_m"]
        lines.append(f"  position error  rmse x {_cm(r['x'])}  y {_cm(r['y'])}  z {_cm(r['z'])}  3d {_cm(r['3d'])} cm"
                     f"   p95 {_cm(m['p95_m'])} cm   max {_cm(m['max_m'])} cm")
        lines.append(f"  per-fix bound   crlb x {_cm(b['x'])}  y {_cm(b['y'])}  z {_cm(b['z'])}  3d {_cm(b['3d'])} cm"
                     f"   (rmse / bound {r['3d'] / b['3d']:.2f})")
        if m.get("coverage_95") is not None:
            ok = m["ok"]
            lines.append(f"  uncertainty     coverage_95 {m['coverage_95']:.3f} (truth inside the 95 % ellipsoid)"
                         f"  nees {m['nees']:.2f}   ok poses {ok['poses']}, worst {_cm(ok['max_m'])} cm, "
                         f"{ok['over_limit']} beyond {ok['limit_m'] * 100:.0f} cm")
    lat, proc = m.get("latency_ms", {}), m.get("processing_ms", {})
    if lat.get("p50") is not None:
        lines.append(f"  updates         {m['update_rate_hz']:.1f} /s   latency p50 {lat['p50']:.1f} ms  "
                     f"p99 {lat['p99']:.1f} ms   host processing p50 {proc['p50']:.3f} ms")
    elif "poses" in m:
        lines.append(f"  updates         none: {m['poses']} poses (too few readings for a fix?)")
    if "poll" in m:
        p = m["poll"]
        lines.append(f"  polls           {p['rate_hz']:.1f} /s  jitter {p['jitter_ms']:.2f} ms  "
                     f"skipped {p['skipped']}  lost replies {p['timeouts']}")
    slots = m.get("slots") or {}
    if slots.get("slot_count"):
        lines.append(f"  time slot       {slots['slot']} of {slots['slot_count']}")
    pairs = (m.get("tdoa") or {}).get("pair_error_m")
    if pairs:
        lines.append(f"  TDoA            {m['tdoa']['tdoa_per_s']:.0f} /s; polled pair means against truth: rms "
                     f"{_mm(pairs['rms'])} mm, mean {_mm(pairs['mean'])}, worst {_mm(pairs['max_abs'])} mm "
                     f"({pairs['means']} means)")
    if pairs and m.get("anchors"):  # a listener's view of each anchor
        lines.append("  anchor  packets  TDoA    clock ppm (against the deck's)")
        for aid, a in sorted(m["anchors"].items(), key=lambda kv: int(kv[0])):
            lines.append(f"  {aid:>6}  {a['packets']:>7}  {a['tdoas']:>6}  {a['clock_skew_ppb'] / 1000:+9.3f}")
    elif m.get("anchors"):
        lines.append("  anchor  success  bad readings  corrected  bias cm  std cm  nlos %   learnt bias cm")
        for aid, a in m["anchors"].items():
            sr = a.get("success_rate")
            rate = "-" if sr is None else f"{sr * 100:.1f}%"
            share = a.get("outlier_share")
            learnt = "-" if a.get("learnt_bias_m") is None else \
                f"{a['learnt_bias_m'] * 100:+6.1f} +- {a['learnt_bias_std_m'] * 100:.1f}" \
                + (" suspect" if a.get("suspect") else "")
            lines.append(f"  {aid:>6}  {rate:>7}  {a.get('bad_readings', 0):>12}"
                         f"  {a.get('corrected', 0):>9}  {_cm(a.get('bias_m')):>7}  {_cm(a.get('std_m')):>6}"
                         f"  {'-' if share is None else f'{share * 100:.0f}':>6}   {learnt}")
    mem = m.get("memory_mb")
    if mem:
        early = f"{mem['after_60s']:.1f} MB after 60 s, " if mem.get("after_60s") is not None else ""
        lines.append(f"  memory          resident {early}{mem['end']:.1f} MB at the end")
    lines.extend(_arena_lines(m))
    for ev in m.get("events", [])[:20]:
        lines.append(f"  event  t={ev['t_s']:7.2f} s  {ev['message']}")
    return "\n".join(lines)


def _arena_lines(m: dict[str, Any]) -> list[str]:
    lines = []
    air, frames = m.get("airtime"), m.get("frames")
    if air and frames:
        lines.append(f"  air             busy {air['overall'] * 100:.1f}% (peak second {air['peak'] * 100:.1f}%)  "
                     f"frames {frames['on_air']}  collisions {frames['collisions']}  "
                     f"PINGs refused out of slot {m.get('out_of_slot', 0)}")
    anchors = m.get("tdoa_anchors")
    if anchors:
        cycle = anchors["cycle"]
        lines.append(f"  TDoA anchors    {anchors['packets_per_s']:.0f} packets/s in {cycle['slot_count']} slots of "
                     f"{cycle['slot_us']} us; late slots {anchors['late']}, TX errors {anchors['tx_errors']}")
    if m.get("sim_speed_x") is not None:
        lines.append(f"  simulation      {m['sim_speed_x']:.1f}x real time")
    return lines


def tags_table(m: dict[str, Any], title: str) -> str:
    """Several Crazyflies: one line each (docs/metrics.md `tags`), then the arena's air."""
    tdoa = m.get("mode") == "tdoa"
    lines = [title, "  tag           slot   rmse 3d  p95    bound   updates/s  fresh/s  "
             + ("TDoA/s  pair rms" if tdoa else "rangings/s  success"),
             "                       cm       cm     cm" + ("                                 cm" if tdoa else "")]
    span = max(float(m.get("duration_s") or 0.0), 1e-9)
    for name, t in (m.get("tags") or {}).items():
        slots = t.get("slots") or {}
        slot = f"{slots['slot']}/{slots['slot_count']}" if slots.get("slot_count") else "-"
        r, b = t.get("rmse_m") or {}, t.get("crlb_rmse_m") or {}
        line = (f"  {name:<12}  {slot:>5}  {_cm(r.get('3d')):>7}  {_cm(t.get('p95_m')):>5}  {_cm(b.get('3d')):>6}"
                f"  {t.get('update_rate_hz', 0.0):>9.1f}  {t.get('fresh_update_rate_hz', 0.0):>7.1f}")
        if "tdoa" in t:  # a listening Crazyflie: its TDoA rate, its polled pairs against the truth
            pair = (t["tdoa"].get("pair_error_m") or {}).get("rms")
            lines.append(line + f"  {t['tdoa']['tdoa_per_s']:>6.0f}  {_cm(pair):>8}")
            continue
        good, total = t.get("good_rangings", 0), t.get("rangings", 0)
        success = f"{good / total * 100:.1f}%" if total else "-"
        lines.append(line + f"  {good / span:>10.1f}  {success:>7}")
    if any("alone" in t for t in (m.get("tags") or {}).values()):
        lines.append("  alone, without slots (the room to itself):  rmse 3d cm   rangings/s   rmse here / alone")
        for name, t in m["tags"].items():
            alone = t.get("alone") or {}
            ratio = t.get("rmse_vs_alone")
            lines.append(f"  {name:<12}  {_cm((alone.get('rmse_m') or {}).get('3d')):>32}"
                         f"  {(alone.get('good_rangings') or 0) / span:>11.1f}"
                         f"  {'-' if ratio is None else f'{ratio:.2f}':>18}")
    lines.extend(_arena_lines(m))
    for name, t in (m.get("tags") or {}).items():
        for ev in t.get("events", [])[:5]:
            lines.append(f"  event  t={ev['t_s']:7.2f} s  {name}: {ev['message']}")
    return "\n".join(lines)
