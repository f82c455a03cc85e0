"""The numbers behind the figures: errors against truth, readings per anchor, true distances,
attitude against truth. Scoring reuses report.accuracy and metrics.ranging_stats, so a figure
shows the same numbers as the metrics table."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uwbloc.estimate.config import LocalizerConfig
from uwbloc.estimate.types import FRESH, REPLACED, VALID
from uwbloc.metrics import AnchorRangingStats, ErrorStats, ranging_stats
from uwbloc.report import RunRecord, accuracy
from uwbloc.truth import TruthTrack

from .data import RunData


class Skip(Exception):
    """A figure's data is not in this run; the message says what is missing."""


@dataclass(frozen=True)
class PositionErrors:
    t: np.ndarray            # s, of the scored poses
    err: np.ndarray          # (N, 3) estimate - truth, m (metrics.py's sign convention)
    stats: ErrorStats
    scored_from_s: float     # the warm-up report.accuracy leaves out
    metrics: dict            # report.accuracy of the files


def estimates_xyz(data: RunData) -> tuple[np.ndarray, np.ndarray]:
    e = data.estimates
    if e is None or not len(e):
        raise Skip("no estimates in the recording")
    xyz = np.column_stack([e["x_m"], e["y_m"], e["z_m"]])
    ok = np.all(np.isfinite(xyz), axis=1)
    return e.t[ok], xyz[ok]


def position_errors(data: RunData) -> PositionErrors:
    """Errors of the estimates against truth at the same instants, scored as `uwbloc sim` does."""
    if "position_errors" not in data.cache:
        try:
            data.cache["position_errors"] = _position_errors(data)
        except Skip as why:
            data.cache["position_errors"] = why
    found = data.cache["position_errors"]
    if isinstance(found, Skip):
        raise found
    return found


def _position_errors(data: RunData) -> PositionErrors:
    if data.truth is None:
        raise Skip("no ground truth (truth.csv has no rows: a real flight without motion capture)")
    t, est = estimates_xyz(data)
    tru = data.truth.position_at(t)
    inside = np.all(np.isfinite(tru), axis=1)
    if inside.sum() < 2:
        raise Skip("no estimate falls inside the truth track's time span")
    rec = RunRecord()
    for ti, p, q in zip(t[inside], est[inside], tru[inside]):
        rec.add(float(ti), p, "ok", (float(q[0]), float(q[1]), float(q[2])))
    m = accuracy(rec, data.anchors, LocalizerConfig().range_std_m)
    t_in, err = t[inside], est[inside] - tru[inside]
    keep = t_in >= t_in[0] + m["scored_from_s"] - 1e-9  # the same poses report.accuracy scored
    return PositionErrors(t_in[keep], err[keep], ErrorStats.from_arrays(est[inside][keep], tru[inside][keep]),
                          float(m["scored_from_s"]), m)


@dataclass(frozen=True)
class Readings:
    """One anchor's readings, from ranges.csv (each ranging) or distances.csv (each poll)."""
    t: np.ndarray            # s: when the value was seen (ranging, or poll)
    d: np.ndarray            # m: the value (0 for a failed ranging in ranges.csv)
    bad: np.ndarray          # bool: a failed ranging (ranges) / the poll holds one (distances)
    fresh: np.ndarray        # bool: a new good reading
    measured_t: np.ndarray   # s: the instant of the value (ranging time, or poll time - age)


@dataclass(frozen=True)
class AnchorReadings:
    source: str              # "ranges.csv" or "distances.csv"
    bad_label: str           # what `bad` counts, for axis labels
    by_anchor: dict[int, Readings]


def readings(data: RunData) -> AnchorReadings:
    if data.ranges is not None:
        log = data.ranges
        out = {}
        for a in data.anchors.ids:
            m = log.anchor_id == a
            d = log.distance_mm[m] / 1000.0
            out[a] = Readings(log.t_s[m], d, d == 0, d > 0, log.t_s[m])
        return AnchorReadings("ranges.csv", "failed rangings", out)
    tab = data.distances
    if tab is None:
        raise Skip("neither ranges.csv nor distances.csv has rows")
    flags = tab["flags"].astype(np.int64)
    out = {}
    for a in data.anchors.ids:
        m = (tab["anchor_id"] == a) & ((flags & VALID) != 0)
        f = flags[m]
        out[a] = Readings(tab.t[m], tab["distance_m"][m], (f & REPLACED) != 0, (f & FRESH) != 0,
                          tab.t[m] - tab["age_ms"][m] / 1000.0)
    return AnchorReadings("distances.csv", "polls holding a failed ranging", out)


def true_ranges(truth: TruthTrack, anchor: np.ndarray, times: np.ndarray) -> np.ndarray:
    """True distance from the anchor to the interpolated truth position; NaN outside the track."""
    return np.linalg.norm(truth.position_at(times) - anchor, axis=1)


def anchor_stats(data: RunData, rd: AnchorReadings) -> dict[int, AnchorRangingStats]:
    """Failure share, and (with truth) bias and std of the good readings, per anchor."""
    out = {}
    for a, r in rd.by_anchor.items():
        true = true_ranges(data.truth, data.anchors.position(a), r.measured_t) if data.truth is not None \
            else np.full(len(r.t), np.nan)
        fresh = r.fresh & np.isfinite(true)  # bias and std only where truth covers the reading
        flags = np.where(fresh, FRESH, 0) | np.where(r.bad, REPLACED, 0)
        out[a] = ranging_stats([a], r.d[:, None], np.nan_to_num(true)[:, None], flags[:, None])[0]
    return out
