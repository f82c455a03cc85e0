"""Recordings of a run: plain CSV files in one folder, written as the run goes, so a crash
loses at most the last second (a timer flushes every file within a second of its last row).
docs/recording.md documents every file and column.

Writing: `Recorder` (a folder), `CsvSink` (one file, row by row) and `write_csv` (one file at
once, atomically). Reading, for `uwbloc replay`, `plot` and `tune`: `read_rows` (one CSV with
its header checked), `read_table` (a recording file as arrays), `load_ranges` (a tag's ranging
log), `load_tdoa` (a listening tag's TDoA log), `load_truth` (a truth track), `read_meta`
(meta.json and anchors.yaml of a folder), `arena_tags` (the Crazyflies' folders of an arena's
recording). A bad file
ends in `InputError` naming the file, line and column; a log whose clock or span no flight has
is refused (uwbloc.limits), so no file can make a replay run for days.
"""
from __future__ import annotations

import csv
import io
import math
import re
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from uwbloc.anchors import AnchorSet, load_anchors
from uwbloc.fileio import OutputError, flush_periodically, stop_flushing, write_json, write_text_atomic
from uwbloc.inputs import InputFileError, csv_rows, ends_cut, load_json
from uwbloc.limits import MAX_LOG_SPAN_S, MAX_LOG_T_MS
from uwbloc.truth import TruthTrack

FORMAT = "uwbloc-recording"
VERSION = 2  # 2: poses.csv carries each pose's position covariance

#: file -> columns. ranges.csv is also `uwbloc replay`'s input format.
COLUMNS: dict[str, tuple[str, ...]] = {
    "ranges.csv": ("t_ms", "anchor_id", "distance_m"),
    "distances.csv": ("t_ms", "anchor_id", "distance_m", "flags", "age_ms"),
    "filtered.csv": ("t_ms", "anchor_id", "raw_m", "corrected_m", "filtered_m"),
    "estimates.csv": ("t_ms", "x_m", "y_m", "z_m"),
    "poses.csv": ("t_ms", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps",
                  "roll_deg", "pitch_deg", "yaw_deg", "status", "latency_ms",
                  "var_x_m2", "var_y_m2", "var_z_m2", "cov_xy_m2", "cov_xz_m2", "cov_yz_m2"),
    "attitude.csv": ("t_ms", "roll_deg", "pitch_deg", "yaw_deg", "corr_roll_deg", "corr_pitch_deg", "corr_yaw_deg"),
    "truth.csv": ("t_ms", "x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg"),
    "events.csv": ("t_ms", "anchor_id", "kind", "message"),
}


#: Files of a simulated arena as a whole, beside its Crazyflies' recordings (docs/recording.md).
ARENA_COLUMNS: dict[str, tuple[str, ...]] = {
    "airtime.csv": ("t_ms", "busy_share"),
}

#: The name of a Crazyflie in an arena, its recording's folder: no path, no dot (never one of
#: the arena's own files), at most 32 characters.
TAG_FOLDER = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,31}$")

#: The files of a recording that replay, plot and tune read (inputs: never to be overwritten).
RECORDING_READS = ("meta.json", "anchors.yaml", "ranges.csv", "truth.csv", "estimates.csv", "poses.csv",
                   "attitude.csv", "distances.csv", "filtered.csv", "metrics.json")


def _meta_of(folder: str | Path) -> dict[str, Any] | None:
    meta = Path(folder) / "meta.json"
    try:
        data = load_json(meta, "meta.json") if meta.is_file() else None
    except InputFileError:
        return None
    return data if isinstance(data, dict) and data.get("format") == FORMAT else None


def is_recording(folder: str | Path) -> bool:
    """The folder holds a uwbloc recording (of one Crazyflie or of an arena): its meta.json says so."""
    return _meta_of(folder) is not None


def arena_tags(folder: str | Path) -> list[str] | None:
    """The Crazyflies' folder names when `folder` holds the recording of an arena of several,
    else None; InputError when its meta.json lists them wrongly."""
    meta = _meta_of(folder)
    tags = meta.get("tags") if meta is not None else None
    if tags is None:
        return None
    names = [t.get("name") for t in tags if isinstance(t, dict)] if isinstance(tags, list) else []
    folders = [n for n in names if isinstance(n, str) and TAG_FOLDER.match(n)]
    if not folders or len(folders) != len(tags) or len(set(folders)) != len(folders):
        raise InputError(f"{Path(folder) / 'meta.json'}: `tags` does not name the Crazyflies' folders")
    return folders


class RecordingError(OSError):
    """The recording folder cannot be written (one line, for the user)."""


class CsvSink:
    """One CSV file written row by row; a timer flushes it within `flush_every_s` of a row, even
    when no further row comes (fileio.flush_periodically)."""

    def __init__(self, path: str | Path, columns: tuple[str, ...], flush_every_s: float = 1.0) -> None:
        self.path = Path(path)
        try:
            self._file: IO[str] = open(self.path, "w", newline="")
        except OSError as e:
            raise RecordingError(f"cannot write {self.path}: {e.strerror or e}") from None
        self._lock = threading.Lock()  # rows come from the run, flushes from the timer thread
        self._writer = csv.writer(self._file)
        self._flush_every = flush_every_s
        self._dirty_since: float | None = None
        self._write(lambda: self._writer.writerow(columns))
        self.flush()
        flush_periodically(self)

    def _write(self, put: Any) -> None:
        with self._lock:
            try:
                put()
            except OSError as e:
                raise RecordingError(f"cannot write {self.path}: {e.strerror or e}") from None
            if self._dirty_since is None:
                self._dirty_since = time.monotonic()

    def row(self, values: tuple[Any, ...] | list[Any]) -> None:
        self._write(lambda: self._writer.writerow(values))

    def rows(self, rows: list[tuple[Any, ...]]) -> None:
        self._write(lambda: self._writer.writerows(rows))

    def flush_if_due(self) -> None:
        since = self._dirty_since
        if since is not None and time.monotonic() - since >= self._flush_every * 0.75:
            self.flush()

    def flush(self) -> None:
        with self._lock:
            if self._file.closed:
                return
            self._dirty_since = None
            try:
                self._file.flush()
            except OSError as e:
                raise RecordingError(f"cannot write {self.path}: {e.strerror or e}") from None

    def close(self) -> None:
        stop_flushing(self)
        with self._lock:
            if self._file.closed:
                return
            try:
                self._file.close()
            except OSError as e:
                raise RecordingError(f"cannot write {self.path}: {e.strerror or e}") from None


class Recorder:
    """A recording folder: meta.json, then one CsvSink per file of COLUMNS."""

    def __init__(self, folder: str | Path, meta: dict[str, Any], files: tuple[str, ...] = tuple(COLUMNS),
                 flush_every_s: float = 1.0) -> None:
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            write_json(self.folder / "meta.json", {"format": FORMAT, "version": VERSION, **meta})
        except (OSError, OutputError) as e:
            raise RecordingError(f"cannot write the recording folder {self.folder}: "
                                 f"{getattr(e, 'strerror', None) or e}") from None
        self._sinks = {name: CsvSink(self.folder / name, COLUMNS[name], flush_every_s) for name in files}
        self.closed = False

    def row(self, name: str, values: tuple[Any, ...] | list[Any]) -> None:
        self._sinks[name].row(values)

    def rows(self, name: str, rows: list[tuple[Any, ...]]) -> None:
        self._sinks[name].rows(rows)

    def flush(self) -> None:
        for sink in self._sinks.values():
            sink.flush()

    def write_json(self, name: str, data: dict[str, Any]) -> None:
        write_json(self.folder / name, data)

    def close(self) -> None:
        if self.closed:
            return
        for sink in self._sinks.values():
            sink.close()
        self.closed = True


def write_csv(path: str | Path, columns: tuple[str, ...], rows: list[tuple[Any, ...]]) -> None:
    """A whole CSV at once, written atomically (a table made when a run ends)."""
    text = io.StringIO(newline="")
    writer = csv.writer(text)
    writer.writerow(columns)
    writer.writerows(rows)
    write_text_atomic(path, text.getvalue())


# --- reading ---------------------------------------------------------------------------------

#: Columns that hold words, not numbers.
TEXT_COLUMNS = frozenset({"status", "kind", "message"})
RANGES_HEADER = COLUMNS["ranges.csv"]
TRUTH_HEADER = COLUMNS["truth.csv"][:4]   # t_ms, x_m, y_m, z_m; the attitude columns are optional
TDOA_HEADER = ("t_ms", "anchor_a", "anchor_b", "tdoa_m")
MAX_TDOA_M = 32.767  # the TDoA page's i16 millimetres


class InputError(ValueError):
    """A recorded file is unusable; the message names the file, line and column."""


def read_rows(path: str | Path, header: tuple[str, ...]) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """The columns of a CSV file (its header must start with `header`) and its non-empty rows,
    each with its line number; read capped and decoded (inputs.csv_rows). A last row cut short
    by a crash (no line end, too few cells) is dropped: recordings are flushed as they go."""
    path = Path(path)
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
            kept.pop()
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


def _log_time(text: str, path: Path, line: int) -> float:
    """t_ms of a tag's log, in seconds: the tag's clock, never negative nor beyond MAX_LOG_T_MS."""
    t_ms = _float(text, path, line, "t_ms")
    if not 0 <= t_ms <= MAX_LOG_T_MS:
        raise InputError(f"{path}:{line}: t_ms {text.strip()} is outside 0-{MAX_LOG_T_MS:g} ms (the tag's clock)")
    return t_ms / 1000


def _time_order(t: list[float], path: Path, what: str) -> np.ndarray:
    """The order that sorts a log's times (a tag logs in time order; be lenient), after checking
    that the log spans one flight at most."""
    if not t:
        raise InputError(f"{path}: no {what}")
    order = np.argsort(np.asarray(t), kind="stable")
    span = t[order[-1]] - t[order[0]]
    if span > MAX_LOG_SPAN_S:
        raise InputError(f"{path}: the {what} span {span:.0f} s (t_ms {t[order[0]] * 1e3:.0f} to "
                         f"{t[order[-1]] * 1e3:.0f}), more than {MAX_LOG_SPAN_S:g} s: one flight per file")
    return order


def _anchor(text: str, known: set[int], path: Path, line: int, column: str) -> int:
    t = text.strip()
    if not t.isdigit():
        raise InputError(f"{path}:{line}: {column} {t!r} is not an anchor id")
    a = int(t)
    if a not in known:
        raise InputError(f"{path}:{line}: anchor {a} is not in the anchors file")
    return a


@dataclass(frozen=True)
class Table:
    """One CSV file of a recording as arrays; times converted to seconds in `t`."""
    name: str
    columns: dict[str, np.ndarray]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.columns[key]

    def __len__(self) -> int:
        return len(self.columns["t_ms"])

    @property
    def t(self) -> np.ndarray:
        return self.columns["t_ms"] / 1000.0


def read_table(path: str | Path, name: str) -> Table:
    """A recording CSV with the columns of COLUMNS[name] (or ARENA_COLUMNS[name]); empty cells are NaN."""
    path = Path(path)
    header = COLUMNS.get(name) or ARENA_COLUMNS[name]
    _, rows = read_rows(path, header)
    n = len(header)  # (a row cut by a crash is already dropped by read_rows)
    data: dict[str, list[Any]] = {c: [] for c in header}
    for line, row in rows:
        if len(row) < n:
            raise InputError(f"{path}:{line}: expected {n} columns ({','.join(header)}), got {len(row)}")
        for c, text in zip(header, row):
            data[c].append(text if c in TEXT_COLUMNS else _cell(text, path, line, c))
    return Table(name, {c: np.asarray(v, dtype=object if c in TEXT_COLUMNS else float) for c, v in data.items()})


def _cell(text: str, path: Path, line: int, column: str) -> float:
    text = text.strip()
    if not text:
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{path}:{line}: {column} {text!r} is not a number") from None


@dataclass(frozen=True)
class RangeLog:
    """A tag's ranging log in time order: one row per ranging, distance 0 for a failed one."""
    t_s: np.ndarray
    anchor_id: np.ndarray
    distance_mm: np.ndarray


def load_ranges(path: str | Path, anchor_ids: tuple[int, ...]) -> RangeLog:
    path = Path(path)
    _, rows = read_rows(path, RANGES_HEADER)
    known = set(anchor_ids)
    t, a, d = [], [], []
    for line, row in rows:
        if len(row) < 3:
            raise InputError(f"{path}:{line}: expected 3 columns, got {len(row)}")
        aid = _anchor(row[1], known, path, line, "anchor_id")
        dist = _float(row[2], path, line, "distance_m")
        if dist < 0 or dist > 65.535:
            raise InputError(f"{path}:{line}: distance_m {dist} is outside 0-65.535 m")
        t.append(_log_time(row[0], path, line))
        a.append(aid)
        d.append(round(dist * 1000))
    order = _time_order(t, path, "ranges")
    return RangeLog(np.asarray(t)[order], np.asarray(a)[order], np.asarray(d, dtype=np.int64)[order])


@dataclass(frozen=True)
class TdoaLog:
    """A listening tag's TDoA log in time order: one row per measurement, tdoa = distance to
    anchor_b minus distance to anchor_a, in micrometres."""
    t_s: np.ndarray
    anchor_a: np.ndarray
    anchor_b: np.ndarray
    tdoa_um: np.ndarray

    def pair_rates(self) -> dict[tuple[int, int], float]:
        """Measurements per second of each pair (a < b), over the log's span."""
        span = max(float(self.t_s[-1] - self.t_s[0]), 1e-3)
        lo = np.minimum(self.anchor_a, self.anchor_b)
        hi = np.maximum(self.anchor_a, self.anchor_b)
        pairs, counts = np.unique(np.c_[lo, hi], axis=0, return_counts=True)
        return {(int(a), int(b)): float(c) / span for (a, b), c in zip(pairs, counts)}


def load_tdoa(path: str | Path, anchor_ids: tuple[int, ...]) -> TdoaLog:
    """A TDoA log (t_ms, anchor_a, anchor_b, tdoa_m: what a Crazyflie's estTDOA event logs as
    idA, idB, distanceDiff, and what `uwbloc import usd` writes)."""
    path = Path(path)
    _, rows = read_rows(path, TDOA_HEADER)
    known = set(anchor_ids)
    t, a, b, v = [], [], [], []
    for line, row in rows:
        if len(row) < 4:
            raise InputError(f"{path}:{line}: expected 4 columns, got {len(row)}")
        ia = _anchor(row[1], known, path, line, "anchor_a")
        ib = _anchor(row[2], known, path, line, "anchor_b")
        if ia == ib:
            raise InputError(f"{path}:{line}: anchor_a and anchor_b are both {ia}")
        tdoa = _float(row[3], path, line, "tdoa_m")
        if abs(tdoa) > MAX_TDOA_M:
            raise InputError(f"{path}:{line}: tdoa_m {tdoa} is outside -{MAX_TDOA_M}..{MAX_TDOA_M} m")
        t.append(_log_time(row[0], path, line))
        a.append(ia)
        b.append(ib)
        v.append(round(tdoa * 1e6))
    order = _time_order(t, path, "TDoA rows")
    return TdoaLog(np.asarray(t)[order], np.asarray(a)[order], np.asarray(b)[order],
                   np.asarray(v, dtype=np.int64)[order])


def load_truth(path: str | Path) -> TruthTrack:
    """The positions of a truth file (t_ms, x_m, y_m, z_m; extra columns are allowed)."""
    path = Path(path)
    _, rows = read_rows(path, TRUTH_HEADER)
    t, p = [], []
    for line, row in rows:
        if len(row) < 4:
            raise InputError(f"{path}:{line}: expected t_ms,x_m,y_m,z_m")
        t.append(_float(row[0], path, line, "t_ms") / 1000)
        p.append([_float(row[i], path, line, TRUTH_HEADER[i]) for i in (1, 2, 3)])
    if len(t) < 2:
        raise InputError(f"{path}: needs at least 2 rows of truth")
    order = np.argsort(t, kind="stable")
    return TruthTrack(np.asarray(t)[order], np.asarray(p)[order])


def read_meta(folder: str | Path) -> tuple[Path, dict[str, Any], AnchorSet]:
    """The parts every recording has: meta.json (checked) and anchors.yaml."""
    d = Path(folder)
    if not d.is_dir():
        raise InputError(f"{d}: not a recording folder (no such directory)")
    meta_path = d / "meta.json"
    if not meta_path.is_file():
        raise InputError(f"{meta_path}: missing (is {d} a recording from `uwbloc sim --out` or `run --out`?)")
    try:
        meta = load_json(meta_path, "meta.json")
    except InputFileError as e:
        raise InputError(str(e)) from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise InputError(f"{meta_path}: not a uwbloc recording (format is not {FORMAT!r})")
    tags = meta.get("tags")
    if isinstance(tags, list) and tags:  # an arena of several Crazyflies (docs/recording.md)
        names = ", ".join(str(t.get("name")) for t in tags if isinstance(t, dict))
        raise InputError(f"{d}: the recording of several Crazyflies; each has its own folder ({names})")
    anchors_path = d / "anchors.yaml"
    if not anchors_path.is_file():
        raise InputError(f"{anchors_path}: missing (the anchors the host used)")
    return d, meta, load_anchors(anchors_path)


def recorded_host_mapping(folder: str | Path) -> dict[str, Any] | None:
    """The `host:` section of the scenario a simulated recording was made with (meta.json), if any.
    (A run given --config records the scenario, not the config: then pass the config instead.)"""
    _, meta, _ = read_meta(folder)
    scenario = meta.get("scenario")
    if not isinstance(scenario, dict):
        return None
    host = scenario.get("host") or {}
    return dict(host) if isinstance(host, dict) else None


def load_ranges_and_truth(folder: str | Path) -> tuple[AnchorSet, RangeLog, TruthTrack]:
    """Anchors, the ranging log and the truth track of a recording (what `uwbloc tune` replays)."""
    d, _, anchors = read_meta(folder)
    ranges_path, truth_path = d / "ranges.csv", d / "truth.csv"
    if not ranges_path.is_file():
        raise InputError(f"{ranges_path}: missing (tuning replays the tag's ranging log, which "
                         "`uwbloc sim --out` records)")
    if not truth_path.is_file():
        raise InputError(f"{truth_path}: missing (tuning scores the estimates against ground truth)")
    log = load_ranges(ranges_path, anchors.ids)
    try:
        truth = load_truth(truth_path)
    except InputError as e:
        raise InputError(f"{e} (tuning scores against ground truth; a real flight needs a "
                         "motion-capture log merged in)") from None
    return anchors, log, truth
