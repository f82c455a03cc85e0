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
    metrics = None
    if (d / "metrics.json").is_file():
        try:
            metrics = load_json(d / "metrics.json", "metrics.json")
        except InputFileError as e:
            raise InputError(str(e)) from None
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
