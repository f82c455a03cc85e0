"""A decoded uSD-card event log as uwbloc's files (docs/usd-import.md):

    estDistance {id, distance}                  -> ranges.csv  (`uwbloc replay --ranges`)
    estTDOA {idA, idB, distanceDiff}            -> tdoa.csv
    estPose {locSrv.x/y/z, locSrv.qx/qy/qz/qw}  -> truth.csv   (`uwbloc replay --truth`)
      (a log without estPose: estPosition {source 0, locSrv.x/y/z}, positions only)
    estAcceleration {acc.x/y/z}, estGyroscope {gyro.x/y/z} -> imu.csv

Times stay on the Crazyflie's clock: t_ms is the event's timestamp (microseconds since the
Crazyflie started) in milliseconds, not shifted to 0, so every file of a log shares it. Rows are
in time order; anchor ids are written as the log numbers them.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from uwbloc.fileio import OutputError, atomic_path, check_paths
from uwbloc.recording import COLUMNS, TDOA_HEADER, is_recording

from .usdlog import EventSeries, UsdLog

IMU_COLUMNS = ("t_ms", "acc_x_g", "acc_y_g", "acc_z_g", "gyro_x_dps", "gyro_y_dps", "gyro_z_dps")
#: ranges.csv holds distances as replay reads them: millimetres in 16 bits (recording.load_ranges)
MAX_DISTANCE_M = 65.535
#: estPosition's `source` for the location service (crazyflie-firmware stabilizer_types.h)
SOURCE_LOCATION_SERVICE = 0
POSITION_VARIABLES = ("locSrv.x", "locSrv.y", "locSrv.z")
QUATERNION_VARIABLES = ("locSrv.qx", "locSrv.qy", "locSrv.qz", "locSrv.qw")

Row = tuple[int, str]                       # (t_us, the row's cells after t_ms, joined)


@dataclass
class Table:
    """One output file: its rows, or why it is not written."""
    name: str
    columns: tuple[str, ...]
    sources: tuple[str, ...]                # event types it is made from
    rows: list[Row] = field(default_factory=list)
    dropped: dict[str, int] = field(default_factory=dict)   # reason -> events left out
    skipped: str | None = None

    def drop(self, reason: str) -> None:
        self.dropped[reason] = self.dropped.get(reason, 0) + 1


def t_ms(t_us: int) -> str:
    """Milliseconds with microsecond decimals, exactly (recording.md's time format)."""
    return f"{t_us // 1000}.{t_us % 1000:03d}"


def _anchor_id(v: float | int | bool) -> int | None:
    f = float(v)
    return int(f) if math.isfinite(f) and f.is_integer() and 0 <= f <= 255 else None


def _cell(v: float, decimals: int) -> str:
    return f"{v:.{decimals}f}" if math.isfinite(v) else ""


def _columns(s: EventSeries, names: Sequence[str]) -> list[list[float | int | bool]] | None:
    cols = [s.column(n) for n in names]
    return None if any(c is None for c in cols) else cols  # type: ignore[return-value]


def _missing(s: EventSeries | None, name: str, variables: Sequence[str], what: str) -> str | None:
    """Why `s` cannot make the file, or None if it can."""
    if s is None:
        return f"the log has no {name} event type"
    if not len(s):
        return f"no {name} events"
    if _columns(s, variables) is None:
        return f"{name} events carry no {', '.join(variables)} ({what})"
    return None


def ranges_table(log: UsdLog) -> Table:
    table = Table("ranges.csv", COLUMNS["ranges.csv"], ("estDistance",))
    s = log.named("estDistance")
    table.skipped = _missing(s, "estDistance", ("id", "distance"), "not the firmware's payload")
    if table.skipped is None and s is not None:
        ids, dist = _columns(s, ("id", "distance")) or []
        for t, a, d in zip(s.t_us, ids, dist):
            aid, dm = _anchor_id(a), float(d)
            if aid is None:
                table.drop("anchor id not an integer 0-255")
            elif not (math.isfinite(dm) and 0.0 <= dm <= MAX_DISTANCE_M):
                table.drop(f"distance outside 0-{MAX_DISTANCE_M} m")
            else:
                table.rows.append((t, f"{aid},{dm:.6f}"))
    return table


def tdoa_table(log: UsdLog) -> Table:
    """tdoa_m = distance to anchor_b - distance to anchor_a: estTDOA's distanceDiff as the
    Kalman filter reads it (crazyflie-firmware mm_tdoa.c: predicted = d1 - d0, anchor 1 = idB)."""
    table = Table("tdoa.csv", TDOA_HEADER, ("estTDOA",))
    s = log.named("estTDOA")
    table.skipped = _missing(s, "estTDOA", ("idA", "idB", "distanceDiff"), "not the firmware's payload")
    if table.skipped is None and s is not None:
        ida, idb, diff = _columns(s, ("idA", "idB", "distanceDiff")) or []
        for t, a, b, d in zip(s.t_us, ida, idb, diff):
            aa, bb, dd = _anchor_id(a), _anchor_id(b), float(d)
            if aa is None or bb is None:
                table.drop("anchor id not an integer 0-255")
            elif not math.isfinite(dd):
                table.drop("distance difference not finite")
            else:
                table.rows.append((t, f"{aa},{bb},{dd:.6f}"))
    return table


def quaternion_rpy_deg(qx: float, qy: float, qz: float, qw: float) -> tuple[float, float, float] | None:
    """Roll, pitch, yaw (degrees; ZYX Euler angles of the body-to-world rotation, z up: the
    truth.csv convention) of a quaternion; None if it is not finite or has no length (none sent)."""
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if not math.isfinite(n) or n < 1e-6:
        return None
    x, y, z, w = qx / n, qy / n, qz / n, qw / n
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return math.degrees(roll), math.degrees(pitch), math.degrees(yaw)


def truth_table(log: UsdLog) -> Table:
    pose, position = log.named("estPose"), log.named("estPosition")
    if ((pose is None or not len(pose)) and position is not None and len(position)
            and _columns(position, POSITION_VARIABLES) is not None):  # positions only (cflib send_extpos)
        table = Table("truth.csv", COLUMNS["truth.csv"], ("estPosition",))
        _truth_rows(table, position, None, position.column("source"))
        return table
    table = Table("truth.csv", COLUMNS["truth.csv"], ("estPose",))
    table.skipped = _missing(pose, "estPose", POSITION_VARIABLES, "log them under on:estPose in config.txt")
    if table.skipped is None and pose is not None:
        _truth_rows(table, pose, _columns(pose, QUATERNION_VARIABLES), None)
    return table


def _truth_rows(table: Table, s: EventSeries, quat: list[list[float | int | bool]] | None,
                source: list[float | int | bool] | None) -> None:
    xs, ys, zs = _columns(s, POSITION_VARIABLES) or []
    no_attitude = ("",) * 3
    for k, t in enumerate(s.t_us):
        if source is not None and float(source[k]) != SOURCE_LOCATION_SERVICE:
            table.drop("not from the location service (estPosition source)")
            continue
        x, y, z = float(xs[k]), float(ys[k]), float(zs[k])
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            table.drop("position not finite")
            continue
        rpy = quaternion_rpy_deg(*(float(q[k]) for q in quat)) if quat is not None else None
        att = (f"{rpy[0]:.4f}", f"{rpy[1]:.4f}", f"{rpy[2]:.4f}") if rpy is not None else no_attitude
        table.rows.append((t, f"{x:.6f},{y:.6f},{z:.6f},{att[0]},{att[1]},{att[2]}"))


def imu_table(log: UsdLog) -> Table:
    """One row per estAcceleration (acc.* in g) or estGyroscope (gyro.* in deg/s) event, the
    other sensor's cells empty: the firmware logs them as separate events."""
    table = Table("imu.csv", IMU_COLUMNS, ("estAcceleration", "estGyroscope"))
    reasons = []
    for name, group, layout, decimals in (("estAcceleration", "acc", "{},,,", 6), ("estGyroscope", "gyro", ",,,{}", 4)):
        s = log.named(name)
        variables = tuple(f"{group}.{a}" for a in "xyz")
        why = _missing(s, name, variables, f"log {', '.join(variables)} under on:{name} in config.txt")
        if why is not None or s is None:
            reasons.append(why or "")
            continue
        fast = layout.format(",".join([f"%.{decimals}f"] * 3))
        finite = math.isfinite
        for t, x, y, z in zip(s.t_us, *(_columns(s, variables) or [])):
            if finite(x) and finite(y) and finite(z):
                table.rows.append((t, fast % (x, y, z)))
            elif finite(x) or finite(y) or finite(z):
                table.rows.append((t, layout.format(",".join(_cell(float(c), decimals) for c in (x, y, z)))))
            else:
                table.drop("no finite value")
    if len(reasons) == 2:
        table.skipped = "; ".join(reasons)
    return table


TABLES: tuple[Callable[[UsdLog], Table], ...] = (ranges_table, tdoa_table, truth_table, imu_table)


def tables(log: UsdLog) -> list[Table]:
    """Every output file the importer knows, each with its rows in time order or a skip reason."""
    out = [make(log) for make in TABLES]
    for table in out:
        table.rows.sort(key=lambda row: row[0])  # stable: events of equal time keep file order
        if table.skipped is None and not table.rows:
            table.skipped = f"no usable {' or '.join(table.sources)} events"
    return out


def check_targets(out_dir: Path, names: Sequence[str], source: Path) -> None:
    """Refuses an output folder that is a file or holds a uwbloc recording (whose files these
    would replace), and a target that is the input log itself (OutputError)."""
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"--out {out_dir} is a file, not a folder")
    if is_recording(out_dir):
        raise OutputError(f"--out {out_dir} holds a uwbloc recording: its files would be replaced; "
                          "import into a new folder")
    check_paths({"LOG": source}, {f"--out's {name}": out_dir / name for name in names})


def write_table(table: Table, out_dir: Path) -> Path:
    """Writes the table atomically: a reader never sees half a file, and an old file is
    replaced whole or not at all."""
    target = out_dir / table.name
    with atomic_path(target) as tmp, open(tmp, "w", newline="") as f:
        f.write(",".join(table.columns) + "\n")
        f.writelines(f"{t_ms(t)},{cells}\n" for t, cells in table.rows)
    return target
