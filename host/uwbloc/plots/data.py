"""A run as the figures and the tuner read it: a recording folder (docs/recording.md), or the
files of a replay. Columns come from `recording.COLUMNS`; ranges and truth files are read by
replay.py's own loaders. A bad file ends in `InputError` naming it; a missing optional file, or
one with a header and no rows (no truth in a real flight), is None plus a note saying so."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorSet, load_anchors
from uwbloc.inputs import InputFileError, load_json
from uwbloc.recording import COLUMNS, FORMAT
from uwbloc.replay import InputError, RangeLog, _rows, load_ranges, load_truth, truth_at

#: Columns that hold words, not numbers.
TEXT_COLUMNS = frozenset({"status", "kind", "message"})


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


@dataclass(frozen=True)
class Truth:
    t: np.ndarray                 # s
    xyz: np.ndarray               # (N, 3) m
    rpy: np.ndarray | None        # (N, 3) degrees, when the file has attitude

    def position_at(self, times: np.ndarray) -> np.ndarray:
        """Positions at `times`, linearly interpolated (replay.truth_at); NaN outside the track."""
        at = truth_at(self.t, self.xyz)
        return np.array([p if (p := at(float(t))) is not None else (math.nan,) * 3 for t in times]).reshape(-1, 3)


@dataclass
class RunData:
    name: str                     # names the run in titles
    source: str                   # meta.json's source: "sim", "run URI", or "replay"
    anchors: AnchorSet
    estimates: Table | None
    truth: Truth | None = None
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


def read_table(path: Path, name: str) -> Table:
    """A recording CSV with the columns of COLUMNS[name]; empty cells are NaN."""
    header = COLUMNS[name]
    _, rows = _rows(path, header)
    n = len(header)  # (a row cut by a crash is already dropped by _rows)
    data: dict[str, list[Any]] = {c: [] for c in header}
    for line, row in rows:
        if len(row) < n:
            raise InputError(f"{path}:{line}: expected {n} columns ({','.join(header)}), got {len(row)}")
        for c, text in zip(header, row):
            data[c].append(text if c in TEXT_COLUMNS else _number(text, path, line, c))
    return Table(name, {c: np.asarray(v, dtype=object if c in TEXT_COLUMNS else float) for c, v in data.items()})


def _number(text: str, path: Path, line: int, column: str) -> float:
    text = text.strip()
    if not text:
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{path}:{line}: {column} {text!r} is not a number") from None


def _folder(folder: str | Path) -> tuple[Path, dict[str, Any], AnchorSet]:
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
    anchors_path = d / "anchors.yaml"
    if not anchors_path.is_file():
        raise InputError(f"{anchors_path}: missing (the anchors the host used)")
    return d, meta, load_anchors(anchors_path)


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


def _truth(table: Table | None) -> Truth | None:
    if table is None or len(table) < 2:
        return None
    xyz = np.column_stack([table["x_m"], table["y_m"], table["z_m"]])
    rpy = np.column_stack([table["roll_deg"], table["pitch_deg"], table["yaw_deg"]])
    return Truth(table.t, xyz, None if np.all(np.isnan(rpy)) else rpy)


def load_recording(folder: str | Path) -> RunData:
    d, meta, anchors = _folder(folder)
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


def replay_data(name: str, anchors: AnchorSet, log: RangeLog, estimates_path: str | Path,
                truth_path: str | Path | None, metrics: dict[str, Any], method: str) -> RunData:
    """What a replay has: its anchors, ranges and truth files, and the estimates it wrote."""
    notes = ["distances.csv, filtered.csv, attitude.csv: a replay of ranges records no polls or attitude"]
    truth = None
    if truth_path is not None:
        t, xyz = load_truth(truth_path)
        truth = Truth(t, xyz, None)
    else:
        notes.append("no --truth file")
    return RunData(name=name, source="replay", anchors=anchors,
                   estimates=read_table(Path(estimates_path), "estimates.csv"), truth=truth, ranges=log,
                   metrics=metrics, method=method, notes=notes)


def recorded_host_mapping(folder: str | Path) -> dict[str, Any] | None:
    """The `host:` section of the scenario a simulated recording was made with (meta.json), if any.
    (A run given --config records the scenario, not the config: then pass the config instead.)"""
    _, meta, _ = _folder(folder)
    scenario = meta.get("scenario")
    if not isinstance(scenario, dict):
        return None
    host = scenario.get("host") or {}
    return dict(host) if isinstance(host, dict) else None


def load_tuning_inputs(folder: str | Path) -> tuple[AnchorSet, RangeLog, Any]:
    """Anchors, the ranging log and the truth track of a recording, for `uwbloc tune`."""
    d, _, anchors = _folder(folder)
    ranges_path, truth_path = d / "ranges.csv", d / "truth.csv"
    if not ranges_path.is_file():
        raise InputError(f"{ranges_path}: missing (tuning replays the tag's ranging log, which "
                         "`uwbloc sim --out` records)")
    if not truth_path.is_file():
        raise InputError(f"{truth_path}: missing (tuning scores the estimates against ground truth)")
    log = load_ranges(ranges_path, anchors.ids)
    try:
        t, xyz = load_truth(truth_path)
    except InputError as e:
        raise InputError(f"{e} (tuning scores against ground truth; a real flight needs a "
                         "motion-capture log merged in)") from None
    return anchors, log, truth_at(t, xyz)
