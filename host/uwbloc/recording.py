"""Recordings of a run: plain CSV files in one folder, written as the run goes, so a crash
loses at most the last second (a timer flushes every file within a second of its last row). docs/recording.md
documents every file and column; `uwbloc replay` and `uwbloc plot` read them back."""
from __future__ import annotations

import csv
import threading
import time
from pathlib import Path
from typing import IO, Any

from uwbloc.outputs import OutputError, flush_periodically, stop_flushing, write_json_atomic

FORMAT = "uwbloc-recording"
VERSION = 1

#: file -> columns. ranges.csv is also `uwbloc replay`'s input format.
COLUMNS: dict[str, tuple[str, ...]] = {
    "ranges.csv": ("t_ms", "anchor_id", "distance_m"),
    "distances.csv": ("t_ms", "anchor_id", "distance_m", "flags", "age_ms"),
    "filtered.csv": ("t_ms", "anchor_id", "raw_m", "corrected_m", "filtered_m"),
    "estimates.csv": ("t_ms", "x_m", "y_m", "z_m"),
    "poses.csv": ("t_ms", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps",
                  "roll_deg", "pitch_deg", "yaw_deg", "status", "latency_ms"),
    "attitude.csv": ("t_ms", "roll_deg", "pitch_deg", "yaw_deg", "corr_roll_deg", "corr_pitch_deg", "corr_yaw_deg"),
    "truth.csv": ("t_ms", "x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg"),
    "events.csv": ("t_ms", "anchor_id", "kind", "message"),
}


#: The files of a recording that replay, plot and tune read (inputs: never to be overwritten).
RECORDING_READS = ("meta.json", "anchors.yaml", "ranges.csv", "truth.csv", "estimates.csv", "poses.csv",
                   "attitude.csv", "distances.csv", "filtered.csv", "metrics.json")


def is_recording(folder: str | Path) -> bool:
    """The folder holds a uwbloc recording: its meta.json says so."""
    from uwbloc.inputs import InputFileError, load_json

    meta = Path(folder) / "meta.json"
    try:
        data = load_json(meta, "meta.json") if meta.is_file() else None
    except InputFileError:
        return False
    return isinstance(data, dict) and data.get("format") == FORMAT


class RecordingError(OSError):
    """The recording folder cannot be written (one line, for the user)."""


class CsvSink:
    """One CSV file written row by row; a timer flushes it within `flush_every_s` of a row, even
    when no further row comes (outputs.flush_periodically)."""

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
            write_json_atomic(self.folder / "meta.json", {"format": FORMAT, "version": VERSION, **meta})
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
        write_json_atomic(self.folder / name, data)

    def close(self) -> None:
        if self.closed:
            return
        for sink in self._sinks.values():
            sink.close()
        self.closed = True
