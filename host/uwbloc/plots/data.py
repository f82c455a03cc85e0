"""A run as the figures read it: a recording folder (docs/recording.md), or the files of a
replay, assembled from the recording reader (`uwbloc.recording`). A bad file ends in
`InputError` naming it; a missing optional file, or one with a header and no rows (no truth in
a real flight), is None plus a note saying so."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet
from uwbloc.inputs import InputFileError, load_json
from uwbloc.recording import InputError, RangeLog, Table, load_ranges, load_truth, read_meta, read_table
from uwbloc.truth import TruthTrack


@dataclass
class RunData:
    name: str                     # names the run in titles
    source: str                   # meta.json's source: "sim", "run URI", or "replay"
    anchors: AnchorSet
    estimates: Table | None
    truth: TruthTrack | None = None
    poses: Table | None = None
    attitude: Table | None = None
    distances: Table | None = None
    filtered: Table | None = None
    ranges: RangeLog | None = None
    metrics: dict[str, Any] | None = None
    method: str | None = None     # the localizer method, when known (a recording does not say)
    notes: list[str] = field(default_factory=list)
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)  # numbers several figures use

    @property
    def t0(self) -> float:
        """Origin of the figures' time axes: the first instant of any file."""
        tables = (self.estimates, self.attitude, self.distances)
        starts = [float(tab.t[0]) for tab in tables if tab is not None and len(tab)]
        if self.ranges is not None:
            starts.append(float(self.ranges.t_s[0]))
        return min(starts) if starts else 0.0


def _optional(d: Path, name: str, notes: list[str]) -> Table | None:
    path = d / name
    if not path.is_file():
        notes.append(f"{name}: not in the recording")
        return None
    table = read_table(path, name)
    if not len(table):
        notes.append(f"{name}: no rows")
        return None
    return table


def _truth(table: Table | None) -> TruthTrack | None:
    if table is None or len(table) < 2:
        return None
    xyz = np.column_stack([table["x_m"], table["y_m"], table["z_m"]])
    rpy = np.column_stack([table["roll_deg"], table["pitch_deg"], table["yaw_deg"]])
    return TruthTrack(table.t, xyz, None if np.all(np.isnan(rpy)) else rpy)


# The keys of metrics.json the summary pages read (docs/metrics.md), each with its shape: a
# number (or null), a mapping of those ("*": any key), a list of one shape, or ANY.
_NUM, _ANY = "a number", "anything"
_XYZ = {"x": _NUM, "y": _NUM, "z": _NUM, "3d": _NUM}
_ONE_CRAZYFLIE: dict[str, Any] = {
    "rmse_m": _XYZ, "crlb_rmse_m": _XYZ, "p95_m": _NUM, "max_m": _NUM, "mean_error_m": [_NUM],
    "update_rate_hz": _NUM, "fresh_update_rate_hz": _NUM, "latency_ms": {"p50": _NUM, "p99": _NUM},
    "poll": {"rate_hz": _NUM, "timeouts": _NUM}, "sim_speed_x": _NUM, "slots": {"slot_count": _NUM, "slot": _NUM},
    "anchors": {"*": {"success_rate": _NUM, "bad_readings": _NUM, "corrected": _NUM, "bias_m": _NUM, "std_m": _NUM}},
    "events": [{"t_s": _NUM, "message": _ANY}],
}
_METRICS: dict[str, Any] = {**_ONE_CRAZYFLIE, "tags": {"*": _ONE_CRAZYFLIE}, "out_of_slot": _NUM,
                            "airtime": {"overall": _NUM, "peak": _NUM}, "frames": {"on_air": _NUM, "collisions": _NUM}}


def _check_shape(value: Any, shape: Any, where: str) -> None:
    if shape == _NUM:
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise InputError(f"{where}: {str(value)[:40]!r} is not a number")
    elif isinstance(shape, dict):
        if not isinstance(value, dict):
            raise InputError(f"{where}: expected a mapping, got {type(value).__name__}")
        for key, item in value.items():
            sub = shape.get(key, shape.get("*"))
            if sub is not None:
                _check_shape(item, sub, f"{where}.{key}")
    elif isinstance(shape, list):
        if not isinstance(value, list):
            raise InputError(f"{where}: expected a list, got {type(value).__name__}")
        for i, item in enumerate(value):
            _check_shape(item, shape[0], f"{where}[{i}]")


def read_metrics(folder: Path) -> dict[str, Any] | None:
    """A recording's metrics.json, or None when it has none; InputError naming the key when a
    value the summary pages read is not what uwbloc writes there."""
    path = folder / "metrics.json"
    if not path.is_file():
        return None
    try:
        data = load_json(path, "metrics.json")
    except InputFileError as e:
        raise InputError(str(e)) from None
    if not isinstance(data, dict):
        return None
    _check_shape(data, _METRICS, str(path))
    return data


def load_recording(folder: str | Path) -> RunData:
    d, meta, anchors = read_meta(folder)
    estimates_path = d / "estimates.csv"
    if not estimates_path.is_file():
        raise InputError(f"{estimates_path}: missing (the host's position estimates)")
    notes: list[str] = []
    estimates = read_table(estimates_path, "estimates.csv")
    if not len(estimates):
        notes.append("estimates.csv: no rows (the host made no estimate)")
    truth_table = _optional(d, "truth.csv", notes)
    ranges = None
    if (d / "ranges.csv").is_file():
        try:
            ranges = load_ranges(d / "ranges.csv", anchors.ids)
        except InputError as e:
            if not str(e).endswith(": no ranges"):
                raise
            notes.append("ranges.csv: no rows")
    else:
        notes.append("ranges.csv: not in the recording (only simulations log each ranging)")
    metrics = read_metrics(d)
    return RunData(
        name=d.resolve().name, source=str(meta.get("source", "?")), anchors=anchors, estimates=estimates,
        truth=_truth(truth_table), poses=_optional(d, "poses.csv", notes),
        attitude=_optional(d, "attitude.csv", notes), distances=_optional(d, "distances.csv", notes),
        filtered=_optional(d, "filtered.csv", notes), ranges=ranges, metrics=metrics, notes=notes)


def replay_data(name: str, anchors: AnchorSet, log: RangeLog | None, estimates_path: str | Path,
                truth_path: str | Path | None, metrics: dict[str, Any], method: str) -> RunData:
    """What a replay has: its anchors, ranges (None for a TDoA replay) and truth files, and the
    estimates it wrote."""
    notes = ["distances.csv, filtered.csv, attitude.csv: a replay records no polls or attitude"]
    if log is None:
        notes.append("a TDoA replay has no ranges: the range figures are left out")
    truth = None
    if truth_path is not None:
        truth = load_truth(truth_path)
    else:
        notes.append("no --truth file")
    return RunData(name=name, source="replay", anchors=anchors,
                   estimates=read_table(Path(estimates_path), "estimates.csv"), truth=truth, ranges=log,
                   metrics=metrics, method=method, notes=notes)
