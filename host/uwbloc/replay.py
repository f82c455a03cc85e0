"""Replaying recorded ranges through the host pipeline (`uwbloc replay`).

A real tag logs one row per ranging (`t_ms,anchor_id,distance_m`, 0 = bad reading), anchors in
any order. The replay feeds those rows into the deck's own distance table (the C core, through
cffi) at their times and polls it every period through the deck's own app server, so the host
sees byte for byte what it would have polled from the Crazyflie.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uwbloc.core.engines import NullRadio, TagEngine, TagSettings
from uwbloc.inputs import InputFileError, csv_rows, ends_cut
from uwbloc.limits import MAX_LOG_SPAN_S, MAX_LOG_T_MS
from uwbloc.outputs import replaced_when_done
from uwbloc.link.transport import Clock, LinkError, Transport
from uwbloc.protocol import ADDR_TAG_BASE, PAN_ID

RANGES_HEADER = ("t_ms", "anchor_id", "distance_m")


class InputError(ValueError):
    """A recorded file is unusable; the message names the file, line and column."""

TRUTH_HEADER = ("t_ms", "x_m", "y_m", "z_m")


@dataclass(frozen=True)
class RangeLog:
    t_s: np.ndarray
    anchor_id: np.ndarray
    distance_mm: np.ndarray


def _rows(path: Path, header: tuple[str, ...]) -> tuple[list[str], list[tuple[int, list[str]]]]:
    try:
        rows = csv_rows(path, path.name)
        first = next(rows, None)
        if first is None:
            raise InputError(f"{path}: empty file (expected the header {','.join(header)})")
        cols = [c.strip() for c in first[1]]
        if tuple(cols[:len(header)]) != header:
            raise InputError(f"{path}: header is {','.join(cols)!r}, expected {','.join(header)!r}")
        kept = [(line, row) for line, row in rows if row]
        if kept and len(kept[-1][1]) < len(header) and ends_cut(path):
            kept.pop()  # a crash mid-row: recordings are flushed as they go (docs/recording.md)
        return cols, kept
    except InputFileError as e:
        raise InputError(str(e)) from None


def _float(text: str, path: Path, line: int, column: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{path}:{line}: {column} {text!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{path}:{line}: {column} {text!r} is not finite")
    return v


def load_ranges(path: str | Path, anchor_ids: tuple[int, ...]) -> RangeLog:
    path = Path(path)
    _, rows = _rows(path, RANGES_HEADER)
    known = set(anchor_ids)
    t, a, d = [], [], []
    for line, row in rows:
        if len(row) < 3:
            raise InputError(f"{path}:{line}: expected 3 columns, got {len(row)}")
        aid_text = row[1].strip()
        if not aid_text.isdigit():
            raise InputError(f"{path}:{line}: anchor_id {aid_text!r} is not an anchor id")
        aid = int(aid_text)
        if aid not in known:
            raise InputError(f"{path}:{line}: anchor {aid} is not in the anchors file")
        dist = _float(row[2], path, line, "distance_m")
        if dist < 0 or dist > 65.535:
            raise InputError(f"{path}:{line}: distance_m {dist} is outside 0-65.535 m")
        t_ms = _float(row[0], path, line, "t_ms")
        if not 0 <= t_ms <= MAX_LOG_T_MS:
            raise InputError(f"{path}:{line}: t_ms {row[0].strip()} is outside 0-{MAX_LOG_T_MS:g} ms (the tag's clock)")
        t.append(t_ms / 1000)
        a.append(aid)
        d.append(round(dist * 1000))
    if not t:
        raise InputError(f"{path}: no ranges")
    order = np.argsort(np.asarray(t), kind="stable")  # a tag logs in time order; be lenient
    span = t[order[-1]] - t[order[0]]
    if span > MAX_LOG_SPAN_S:
        raise InputError(f"{path}: the ranges span {span:.0f} s (t_ms {t[order[0]] * 1e3:.0f} to "
                         f"{t[order[-1]] * 1e3:.0f}), more than {MAX_LOG_SPAN_S:g} s: one flight per file")
    return RangeLog(np.asarray(t)[order], np.asarray(a)[order], np.asarray(d, dtype=np.int64)[order])


def load_truth(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and positions (N, 3) of a truth file (extra columns are allowed)."""
    path = Path(path)
    _, rows = _rows(path, TRUTH_HEADER)
    t, p = [], []
    for line, row in rows:
        if len(row) < 4:
            raise InputError(f"{path}:{line}: expected t_ms,x_m,y_m,z_m")
        t.append(_float(row[0], path, line, "t_ms") / 1000)
        p.append([_float(row[i], path, line, TRUTH_HEADER[i]) for i in (1, 2, 3)])
    if len(t) < 2:
        raise InputError(f"{path}: needs at least 2 rows of truth")
    order = np.argsort(t, kind="stable")
    return np.asarray(t)[order], np.asarray(p)[order]


def truth_at(times: np.ndarray, positions: np.ndarray) -> Callable[[float], tuple[float, float, float] | None]:
    """Linear interpolation of a truth track; None outside it."""
    def at(t: float) -> tuple[float, float, float] | None:
        if t < times[0] or t > times[-1]:
            return None
        return tuple(float(np.interp(t, times, positions[:, i])) for i in range(3))  # type: ignore[return-value]
    return at


class _LogClock:
    def __init__(self, t0: float) -> None:
        self.t = t0

    def now(self) -> float:
        return self.t

    def sleep_until(self, t: float) -> None:
        self.t = max(self.t, t)


class ReplayTransport(Transport):
    uri = "replay://"

    def __init__(self, log: RangeLog, anchor_ids: tuple[int, ...], stale_us: int = 300_000) -> None:
        self.log = log
        self.deck = TagEngine(NullRadio(), TagSettings(pan_id=PAN_ID, address=ADDR_TAG_BASE, anchor_ids=anchor_ids,
                                                      stale_us=stale_us))
        self._index = {a: i for i, a in enumerate(anchor_ids)}
        self._next = 0
        self._clock = _LogClock(float(log.t_s[0]))
        self.rangings_seen = 0

    @property
    def clock(self) -> Clock:
        return self._clock

    @property
    def t_end(self) -> float:
        return float(self.log.t_s[-1])

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def request(self, packet: bytes, timeout_s: float, accept: Callable[[bytes], bool] | None = None) -> bytes | None:
        if len(packet) > 30:
            raise LinkError("packet does not fit the app channel")
        now = self._clock.t
        log, i = self.log, self._next
        while i < len(log.t_s) and log.t_s[i] <= now:
            self.deck.table_update(self._index[int(log.anchor_id[i])], int(log.distance_mm[i]), round(log.t_s[i] * 1e6))
            i += 1
        self.rangings_seen += i - self._next
        self._next = i
        reply = self.deck.handle_app(packet, round(now * 1e6))
        return reply if accept is None or accept(reply) else None


def run_replay(anchors: "AnchorSet", log: RangeLog, settings: "HostSettings", out: str | Path,
               truth: Callable[[float], tuple[float, float, float] | None] | None = None,
               progress: Callable[[float, float], None] | None = None) -> dict:
    """Replay `log` through the pipeline, write estimates to `out`; returns the metrics."""
    from uwbloc.pipeline.runner import HostPipeline
    from uwbloc.recording import CsvSink
    from uwbloc.report import RunRecord, pipeline_metrics

    transport = ReplayTransport(log, anchors.ids)
    pipeline = HostPipeline(transport, anchors, settings)
    record = RunRecord()
    duration = transport.t_end - transport.clock.now()
    t0 = transport.clock.now()
    with replaced_when_done(out) as partial:  # an earlier estimates file stays until this one is whole
        sink = CsvSink(partial, ("t_ms", "x_m", "y_m", "z_m"))
        try:
            for pose in pipeline.run(duration):
                p = pose.position
                sink.row((f"{pose.t * 1e3:.3f}", f"{p[0]:.5f}", f"{p[1]:.5f}", f"{p[2]:.5f}"))
                if truth is not None:
                    tr = truth(pose.t)
                    if tr is not None:
                        record.add(pose.t, p, pose.status, tr)
                if progress is not None:
                    progress(pose.t - t0, duration)
        finally:
            sink.close()
            pipeline.close()
    metrics: dict = {"source": "replay", "duration_s": duration}
    metrics.update(pipeline_metrics(pipeline, record, anchors, settings.localizer.range_std_m))
    metrics["anchors"] = anchor_counts(log, anchors.ids, pipeline)
    return metrics


def anchor_counts(log: RangeLog, anchor_ids: tuple[int, ...], pipeline: object) -> dict:
    out = {}
    corr = getattr(getattr(pipeline, "localizer").correction, "counts", None)
    for j, a in enumerate(anchor_ids):
        mine = log.distance_mm[log.anchor_id == a]
        bad = int(np.sum(mine == 0))
        out[str(a)] = {"rangings": int(mine.size), "bad_readings": bad,
                       "success_rate": 1 - bad / mine.size if mine.size else None,
                       "corrected": int(corr[j]) if corr is not None else 0}
    return out


if False:  # typing only
    from uwbloc.anchors import AnchorSet
    from uwbloc.pipeline.runner import HostSettings
